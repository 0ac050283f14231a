file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_discontinuity STATIC ${sources})
target_include_directories(penumbra_discontinuity PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_discontinuity PUBLIC penumbra_scene PRIVATE penumbra_raytrace TBB::tbb CGAL::CGAL penumbra_warnings)
