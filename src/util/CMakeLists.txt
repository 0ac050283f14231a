file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(penumbra_util STATIC ${sources})
target_include_directories(penumbra_util PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(penumbra_util PRIVATE penumbra_warnings)
