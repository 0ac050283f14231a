# The penumbra command line: main.cpp builds the app and runs the subcommand
# given; each subcommand is in its own *_command.cpp (commands.h).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(penumbra ${sources})
target_link_libraries(penumbra PRIVATE penumbra_output CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb penumbra_warnings)
