# The whole solve (scene -> mesh -> transport -> solver) and the hand-off
# type it makes (solution.h), which output reads and writes.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_pipeline STATIC ${sources})
target_include_directories(penumbra_pipeline PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_pipeline PUBLIC penumbra_solve penumbra_transport penumbra_basis PRIVATE penumbra_raytrace TBB::tbb penumbra_warnings)
