file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_scene STATIC ${sources})
target_include_directories(penumbra_scene PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_scene PUBLIC penumbra_geometry PRIVATE tinyobjloader::tinyobjloader_double TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json CGAL::CGAL penumbra_warnings)
# The generator's output must be the same bits on every machine: no fused
# multiply-add contraction (GCC contracts by default where FMA exists).
set_source_files_properties(generate.cpp interior_layout.cpp interior_furniture.cpp interior_writer.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
