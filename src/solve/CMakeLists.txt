file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_solve STATIC ${sources})
target_include_directories(penumbra_solve PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_solve PUBLIC penumbra_transport penumbra_basis PRIVATE TBB::tbb Eigen3::Eigen penumbra_warnings)
