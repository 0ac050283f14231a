file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_basis STATIC ${sources})
target_include_directories(penumbra_basis PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_basis PUBLIC penumbra_mesh PRIVATE Eigen3::Eigen penumbra_warnings)
