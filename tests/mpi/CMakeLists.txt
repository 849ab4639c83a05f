# MPI tests (label mpi; docs/parallel.md): the halo exchange, the migration and the distributed step (against the
# single process, bit for bit) under mpirun at 1–4 ranks, oversubscribed (these
# machines have 2 cores), one OpenMP thread per rank. Built where MPI is (JAMFLOW_HAVE_MPI).
if(JAMFLOW_HAVE_MPI)
  foreach(name halo_exchange migration distributed_step)
    add_executable(jamflow_mpi_${name}_test test_${name}.cpp)
    target_link_libraries(jamflow_mpi_${name}_test PRIVATE jamflow_mpi jamflow_warnings)
  endforeach()
  jamflow_scaled_timeout(MPI_TIMEOUT 120)
  set(MPI_TEST_ENV "OMP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  if(JAMFLOW_SANITIZE)
    # Open MPI 4.1 leaves blocks allocated at MPI_Finalize, many from plugins it has unloaded by then (frames
    # "<unknown module>", which no suppression can name): leak checking is off for these tests only; every
    # other sanitizer check stays fatal, and the engine's own allocations are leak-checked by the other tests.
    list(APPEND MPI_TEST_ENV "ASAN_OPTIONS=abort_on_error=1:detect_leaks=0:strict_string_checks=1:check_initialization_order=1")
  endif()
  foreach(r 1 2 3 4)
    foreach(name halo_exchange migration distributed_step)
      add_test(NAME mpi.${name}.np${r}
               COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${r} ${MPIEXEC_PREFLAGS}
                       $<TARGET_FILE:jamflow_mpi_${name}_test> ${MPIEXEC_POSTFLAGS})
      # Open MPI: allow more ranks than cores, and root (CI containers run as root). PROCESSORS: the ranks
      # claim their CTest slots (capped at -j), so that ctest -j 2 runs nothing beside four ranks on two
      # cores: a rank descheduled by another test stalls every collective (10× slower under two busy
      # processes, past the timeout).
      set_tests_properties(mpi.${name}.np${r} PROPERTIES LABELS mpi TIMEOUT ${MPI_TIMEOUT} PROCESSORS ${r}
        ENVIRONMENT "${MPI_TEST_ENV}")
    endforeach()
  endforeach()
endif()
