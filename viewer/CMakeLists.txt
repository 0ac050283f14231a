# The browser viewer (`penumbra view`): viewer/src/*.js and three.js bundled by
# esbuild into one script, embedded into the binary as a C++ string
# (penumbra_viewer_script, defining output/viewer_script.h), so the binary
# writes self-contained pages wherever it is run from. npm installs the exact
# versions of package-lock.json into the build folder (the source tree stays
# free of node_modules); scripts/setup.sh installs Node and npm.
find_program(PENUMBRA_NODE node)
find_program(PENUMBRA_NPM npm)
if(NOT PENUMBRA_NODE OR NOT PENUMBRA_NPM)
  message(FATAL_ERROR "node and npm are needed to build the viewer: run scripts/setup.sh "
                      "(Debian's nodejs and npm packages)")
endif()

set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(installed ${npm_dir}/node_modules/.package-lock.json)
add_custom_command(
  OUTPUT ${installed}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${npm_dir}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${npm_dir}
  COMMAND ${PENUMBRA_NPM} ci --no-audit --no-fund --loglevel=error
  WORKING_DIRECTORY ${npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "Installing the viewer's npm packages (npm ci)"
  VERBATIM)

file(GLOB viewer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
set(bundle ${CMAKE_CURRENT_BINARY_DIR}/viewer.bundle.js)
add_custom_command(
  OUTPUT ${bundle}
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${npm_dir}/node_modules
          ${npm_dir}/node_modules/.bin/esbuild ${CMAKE_CURRENT_SOURCE_DIR}/src/viewer.js
          --bundle --minify --format=iife --target=es2020 --log-level=warning
          --outfile=${bundle}
  DEPENDS ${viewer_sources} ${installed}
  COMMENT "Bundling the viewer (esbuild)"
  VERBATIM)

set(embedded ${CMAKE_CURRENT_BINARY_DIR}/viewer_script.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${PENUMBRA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/embed.mjs ${bundle} ${embedded}
  DEPENDS ${bundle} ${CMAKE_CURRENT_SOURCE_DIR}/embed.mjs
  COMMENT "Embedding the viewer script"
  VERBATIM)

add_library(penumbra_viewer_script STATIC ${embedded})
target_include_directories(penumbra_viewer_script PUBLIC ${PROJECT_SOURCE_DIR}/src)
