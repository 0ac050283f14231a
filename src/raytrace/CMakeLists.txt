file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_raytrace STATIC ${sources})
target_include_directories(penumbra_raytrace PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_raytrace PUBLIC penumbra_scene PRIVATE embree TBB::tbb penumbra_warnings)
