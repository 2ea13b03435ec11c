# The viewer's script: web/src bundled with three.js and uPlot (pinned in package-lock.json) into
# one file by esbuild, when node and web/node_modules (`npm ci` in web/) are there. Without them
# armkit still builds and `armkit view` says what is missing (ARMKIT_VIEW_MISSING).
find_program(ARMKIT_NODE node)
set(ARMKIT_VIEW_SCRIPT "${CMAKE_BINARY_DIR}/web/armkit-view.js" PARENT_SCOPE)
set(bundle "${CMAKE_BINARY_DIR}/web/armkit-view.js")
set(modules "${CMAKE_CURRENT_SOURCE_DIR}/node_modules")
if(NOT ARMKIT_NODE OR NOT EXISTS "${ARMKIT_NODE}")
  set(missing "node was not found when armkit was configured")
elseif(NOT EXISTS "${modules}/esbuild" OR NOT EXISTS "${modules}/three" OR NOT EXISTS "${modules}/uplot")
  set(missing "web/node_modules is missing: run `npm ci` in web/, then configure again")
else()
  set(missing "")
endif()
set(ARMKIT_VIEW_MISSING "${missing}" PARENT_SCOPE)
if(missing)
  message(STATUS "armkit: viewer script not built (${missing})")
  return()
endif()
file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*")
add_custom_command(OUTPUT "${bundle}"
  COMMAND "${ARMKIT_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/build.mjs" "${bundle}"
  DEPENDS ${sources} "${CMAKE_CURRENT_SOURCE_DIR}/build.mjs" "${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json"
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  COMMENT "Bundling the viewer script (esbuild)" VERBATIM)
add_custom_target(armkit_web ALL DEPENDS "${bundle}")
install(FILES "${bundle}" DESTINATION ${CMAKE_INSTALL_DATADIR}/armkit/web)
