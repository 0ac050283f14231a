add_executable(penumbra main.cpp)
target_link_libraries(penumbra PRIVATE penumbra_output CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb penumbra_warnings)
