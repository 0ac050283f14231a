file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_output STATIC ${sources})
target_include_directories(penumbra_output PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_output PUBLIC penumbra_basis penumbra_pipeline penumbra_raytrace PRIVATE PkgConfig::STB nlohmann_json::nlohmann_json TBB::tbb TinyGLTF::TinyGLTF OpenEXR::OpenEXR penumbra_viewer_script penumbra_warnings)
