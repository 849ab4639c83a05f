add_executable(jamflow main.cpp)
target_link_libraries(jamflow PRIVATE jamflow_core CLI11::CLI11 jamflow_warnings)
set_target_properties(jamflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
