# Google Benchmark micro-benchmarks: each fast path beside a naive reference loop.
find_package(benchmark REQUIRED)
add_executable(jamflow_micro micro.cpp)
target_link_libraries(jamflow_micro PRIVATE jamflow_core benchmark::benchmark jamflow_warnings)
set_target_properties(jamflow_micro PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# A cache line's round trip between two threads (what a second thread pays per boundary record and step).
find_package(Threads REQUIRED)
add_executable(jamflow_core_to_core core_to_core.cpp)
target_link_libraries(jamflow_core_to_core PRIVATE Threads::Threads jamflow_warnings)
set_target_properties(jamflow_core_to_core PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Records written by one thread and read by another: the step's passes in miniature, partners shared or not.
find_package(OpenMP REQUIRED)
add_executable(jamflow_boundary_records boundary_records.cpp)
target_link_libraries(jamflow_boundary_records PRIVATE OpenMP::OpenMP_CXX jamflow_warnings)
set_target_properties(jamflow_boundary_records PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# The distributed step against the single process (mpirun; docs/parallel.md), where MPI is.
if(JAMFLOW_HAVE_MPI)
  add_executable(jamflow_mpi_step mpi_step.cpp)
  target_link_libraries(jamflow_mpi_step PRIVATE jamflow_mpi jamflow_warnings)
  set_target_properties(jamflow_mpi_step PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
