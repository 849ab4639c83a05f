# Unit, regression and physics tests of the engine (GoogleTest, discovered by CTest).
#   jamflow_unit_tests     fast checks: box, force law, forces vs reference, neighbour list, config, golden files,
#                          checkpoints, deferred steps, the in-process Simulation and pairsWithin (label "unit"). CTest names "unit.<Suite>.<Test>".
#   jamflow_physics_tests  slower dynamical checks (label "physics"): exact two-body collision, momentum conservation, energy
#                          balance and velocity profile in steady shear. CTest names "unit_physics.<Suite>.<Test>".
# Tests run with OMP_NUM_THREADS=1 (small systems on a small shared machine run much faster single-threaded);
# Forces.BitIdenticalForAnyThreadCount switches between 1, 2 and 3 threads itself.
# Golden files live in golden/; regenerate them with JAMFLOW_REGEN_GOLDEN=1 (see test_golden.cpp).
add_executable(jamflow_unit_tests
  test_box.cpp
  test_contact.cpp
  test_forces.cpp
  test_neighbor_list.cpp
  test_config.cpp
  test_golden.cpp
  test_checkpoint.cpp
  test_work_split.cpp
  test_thread_probe.cpp
  test_exact_sum.cpp
  test_decomposition.cpp
  test_system.cpp
  test_statistics.cpp
  test_interchange.cpp
  test_simulation.cpp
)
target_link_libraries(jamflow_unit_tests PRIVATE jamflow_core ZLIB::ZLIB GTest::gtest_main jamflow_warnings)
target_compile_definitions(jamflow_unit_tests PRIVATE JAMFLOW_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
jamflow_scaled_timeout(UNIT_TIMEOUT 60)
jamflow_scaled_timeout(PHYSICS_TIMEOUT 120)
gtest_discover_tests(jamflow_unit_tests TEST_PREFIX "unit." DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES
                     PROPERTIES LABELS unit TIMEOUT ${UNIT_TIMEOUT} ENVIRONMENT OMP_NUM_THREADS=1)

add_executable(jamflow_physics_tests
  test_collision.cpp
  test_conservation.cpp
  test_steady_shear.cpp
)
target_link_libraries(jamflow_physics_tests PRIVATE jamflow_core GTest::gtest_main jamflow_warnings)
gtest_discover_tests(jamflow_physics_tests TEST_PREFIX "unit_physics." DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES
                     PROPERTIES LABELS physics TIMEOUT ${PHYSICS_TIMEOUT} ENVIRONMENT OMP_NUM_THREADS=1)

# jamflow_interchange_probe: the engine's forces, stresses and contacts on a file imported as `run --from FILE`
# does, for the CLI tests that compare them with LAMMPS and GSD readers (tests/cli/test_export.py).
add_executable(jamflow_interchange_probe interchange_probe.cpp)
target_link_libraries(jamflow_interchange_probe PRIVATE jamflow_core jamflow_warnings)
