# Reliability tests of the command line (issue 6; docs/reliability.md). Python 3 scripts (standard library only)
# that drive the jamflow binary; each gets the binary and a work folder in the build tree:
#   cli.fixture              builds the finished runs the other tests copy (CTest fixture cli_base)
#   cli.bad_input.<case>     the bad-input catalogue: exit 2, a one/two-line message naming the problem,
#                            existing output untouched (test_bad_input.py --list names the cases)
#   cli.crash.*              SIGKILL at random moments + --resume, SIGINT/SIGTERM, checkpoint fallback
#   cli.disk_full.*          ulimit -f (EFBIG) and a small tmpfs (ENOSPC; skipped where mounting is not allowed)
#   cli.blowup.*             exit 3 with a diagnosis
#   cli.lock.*               one writer per run / study directory (flock), stale locks after SIGKILL
#   cli.study_faults.*       kill -9 of a study at random moments, then --resume; a failing point reported, others go on
#   cli.validation_limits    run-validation fails on each missed limit (S/P/T, error estimates, balance, profile)
#   cli.h5md                 trajectory.h5 against the H5MD 1.1 spec (h5py) and Debian's MDAnalysis
#   cli.determinism          bit-identical thermo.csv for the same seed, also between 1 and 2 threads
#   cli.export.*             jamflow export / run --from FILE against gsd.hoomd and LAMMPS (test_export.py)
#   cli.progress             plain progress lines (no "\r") when stderr is a file, the in-place line on a terminal
# Scripts exit 77 when a case cannot run here (CTest reports it as skipped, with the reason in the output).
set(JAMFLOW_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 interpreter of the CLI reliability tests")
set(CLI_TESTS ${CMAKE_CURRENT_SOURCE_DIR})
set(CLI_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
set(CLI_ENV PYTHONDONTWRITEBYTECODE=1 OMP_WAIT_POLICY=PASSIVE)

function(jamflow_cli_test name timeout)
  add_test(NAME cli.${name} COMMAND ${JAMFLOW_PYTHON} ${ARGN})
  jamflow_scaled_timeout(timeout ${timeout})
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli;reliability" TIMEOUT ${timeout} SKIP_RETURN_CODE 77
                       ENVIRONMENT "${CLI_ENV}")
endfunction()

jamflow_cli_test(fixture 120 ${CLI_TESTS}/fixture.py ${JAMFLOW_BIN} ${CLI_WORK})
set_tests_properties(cli.fixture PROPERTIES FIXTURES_SETUP cli_base)

# One CTest test per catalogue case (the list is read from the script at configure time).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CLI_TESTS}/test_bad_input.py)
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONDONTWRITEBYTECODE=1
                        ${JAMFLOW_PYTHON} ${CLI_TESTS}/test_bad_input.py - - --list
                OUTPUT_VARIABLE _cases RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "tests/cli: cannot list the bad-input cases: ${_err}")
endif()
string(REPLACE "\n" ";" _cases "${_cases}")
foreach(c IN LISTS _cases)
  if(c)
    jamflow_cli_test(bad_input.${c} 120 ${CLI_TESTS}/test_bad_input.py ${JAMFLOW_BIN} ${CLI_WORK} ${c})
    set_tests_properties(cli.bad_input.${c} PROPERTIES FIXTURES_REQUIRED cli_base)
  endif()
endforeach()

jamflow_cli_test(crash.sigkill 300 ${CLI_TESTS}/test_crash.py ${JAMFLOW_BIN} ${CLI_WORK} sigkill --kills 12 --threads 2)
jamflow_cli_test(crash.sigint 180 ${CLI_TESTS}/test_crash.py ${JAMFLOW_BIN} ${CLI_WORK} sigint)
jamflow_cli_test(crash.sigterm 180 ${CLI_TESTS}/test_crash.py ${JAMFLOW_BIN} ${CLI_WORK} sigterm)
jamflow_cli_test(crash.fallback 180 ${CLI_TESTS}/test_crash.py ${JAMFLOW_BIN} ${CLI_WORK} fallback)

foreach(m checkpoint trajectory small after_fallback tmpfs)
  jamflow_cli_test(disk_full.${m} 180 ${CLI_TESTS}/test_disk_full.py ${JAMFLOW_BIN} ${CLI_WORK} ${m})
endforeach()

jamflow_cli_test(blowup.config 90 ${CLI_TESTS}/test_blowup.py ${JAMFLOW_BIN} ${CLI_WORK} config)
jamflow_cli_test(blowup.nan 90 ${CLI_TESTS}/test_blowup.py ${JAMFLOW_BIN} ${CLI_WORK} nan)
set_tests_properties(cli.blowup.nan PROPERTIES FIXTURES_REQUIRED cli_base)

# One writer per directory: a second run / resume / analyze / study gets exit 2 naming the holder; kill -9 leaves no lock
foreach(c run_run run_resume analyze_run study_run stale race)
  jamflow_cli_test(lock.${c} 120 ${CLI_TESTS}/test_lock.py ${JAMFLOW_BIN} ${CLI_WORK} ${c})
endforeach()
# Studies under faults: 12 random SIGKILLs of a --jobs 2 study, then --resume = the uninterrupted results; a point
# that cannot run is reported, the other chain finishes, exit 2
jamflow_cli_test(study_faults.kills 300 ${CLI_TESTS}/test_study_faults.py ${JAMFLOW_BIN} ${CLI_WORK} kills --kills 12)
jamflow_cli_test(study_faults.failing_point 180 ${CLI_TESTS}/test_study_faults.py ${JAMFLOW_BIN} ${CLI_WORK} failing_point)
# validation/run-validation exits 1 when a limit of docs/validation.md is missed (on the measured summaries)
jamflow_cli_test(validation_limits 60 ${CLI_TESTS}/test_validation_limits.py ${CMAKE_SOURCE_DIR} ${CLI_WORK})
# trajectory.h5 is H5MD 1.1 that h5py and MDAnalysis read correctly (the sheared box included)
jamflow_cli_test(h5md 120 ${CLI_TESTS}/test_h5md.py ${JAMFLOW_BIN} ${CLI_WORK})
jamflow_cli_test(determinism 300 ${CLI_TESTS}/test_determinism.py ${JAMFLOW_BIN} ${CLI_WORK})
jamflow_cli_test(openmp_env 300 ${CLI_TESTS}/test_openmp_env.py ${JAMFLOW_BIN} ${CLI_WORK})
# Started by mpirun / srun with several ranks: analyze and export (and run and study, built without MPI) exit 2
# with one line
jamflow_cli_test(mpi_launch 300 ${CLI_TESTS}/test_mpi_launch.py ${JAMFLOW_BIN} ${CLI_WORK})
# mpirun -np R jamflow run: the single process's results at R = 2, 3, 4, kill -9 of a rank and resume at another R
jamflow_cli_test(mpi_run 600 ${CLI_TESTS}/test_mpi_run.py ${JAMFLOW_BIN} ${CLI_WORK})
# mpirun -np R jamflow study --ranks-per-point K: the single process's study at K = 1 and 2, SIGTERM and kill -9
# then --resume at another R
jamflow_cli_test(mpi_study 600 ${CLI_TESTS}/test_mpi_study.py ${JAMFLOW_BIN} ${CLI_WORK})
# Their mpirun ranks claim CTest slots as the MPI unit tests do (tests/mpi/CMakeLists.txt says why).
set_tests_properties(cli.mpi_launch PROPERTIES PROCESSORS 2)
set_tests_properties(cli.mpi_run cli.mpi_study PROPERTIES PROCESSORS 4)
jamflow_cli_test(progress 120 ${CLI_TESTS}/test_progress.py ${JAMFLOW_BIN} ${CLI_WORK})

# jamflow export and run --from FILE (tests/cli/test_export.py; docs/interchange.md): GSD checked with gsd.hoomd,
# LAMMPS data and dump with lmp itself (forces, pressure, stress within 1e-10), round trips, bad input.
set(EXPORT_PROBE $<TARGET_FILE:jamflow_interchange_probe>)
jamflow_cli_test(export.fixture 120 ${CLI_TESTS}/test_export.py ${JAMFLOW_BIN} ${CLI_WORK} ${EXPORT_PROBE} fixture)
set_tests_properties(cli.export.fixture PROPERTIES FIXTURES_SETUP cli_export)
foreach(c formats lammps roundtrip bad_input)
  jamflow_cli_test(export.${c} 180 ${CLI_TESTS}/test_export.py ${JAMFLOW_BIN} ${CLI_WORK} ${EXPORT_PROBE} ${c})
  set_tests_properties(cli.export.${c} PROPERTIES FIXTURES_REQUIRED cli_export)
endforeach()
