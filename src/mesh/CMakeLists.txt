file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_mesh STATIC ${sources})
target_include_directories(penumbra_mesh PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_mesh PUBLIC penumbra_scene penumbra_discontinuity PRIVATE CGAL::CGAL TBB::tbb penumbra_warnings)
