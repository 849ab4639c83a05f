add_executable(jamflow main.cpp cmd_run.cpp cmd_analyze.cpp cmd_study.cpp)
target_include_directories(jamflow PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jamflow PRIVATE jamflow_core CLI11::CLI11 jamflow_warnings)
set_target_properties(jamflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
