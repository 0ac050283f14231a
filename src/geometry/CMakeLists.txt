file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_geometry STATIC ${sources})
target_include_directories(penumbra_geometry PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_geometry PUBLIC penumbra_util PRIVATE CGAL::CGAL penumbra_warnings)
