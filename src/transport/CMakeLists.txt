file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_transport STATIC ${sources})
target_include_directories(penumbra_transport PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_transport PUBLIC penumbra_mesh penumbra_basis penumbra_raytrace PRIVATE CGAL::CGAL TBB::tbb penumbra_warnings)
