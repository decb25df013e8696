# web/: the browser viewer of dem-replay --html. npm ci installs the pinned packages
# (package-lock.json) into the build tree and esbuild bundles src/viewer.js with three.js into
# one classic script, dist/viewer.js, which dem-replay copies beside each page's data.
find_program(DEM_NPM npm)
if(NOT DEM_NPM)
  message(FATAL_ERROR "npm not found: the browser viewer is bundled at build time (scripts/install-deps installs "
                      "node and npm), or configure with -DDEM_BUILD_WEB=OFF to build without it")
endif()
set(work ${CMAKE_CURRENT_BINARY_DIR})
set(stamp ${work}/node_modules/.package-lock.json)
add_custom_command(OUTPUT ${stamp}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${work}
  # From the lockfile only; no install scripts (esbuild's only checks its binary).
  COMMAND ${DEM_NPM} ci --ignore-scripts --no-audit --no-fund --loglevel=error
  WORKING_DIRECTORY ${work}
  DEPENDS package.json package-lock.json
  COMMENT "npm ci: the viewer's pinned packages")
add_custom_command(OUTPUT ${DEM_WEB_ASSETS_DIR}/viewer.js ${DEM_WEB_ASSETS_DIR}/index.html
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/src ${work}/src
  COMMAND ${work}/node_modules/.bin/esbuild src/viewer.js --bundle --minify --format=iife --target=es2020
          --log-level=warning --outfile=${DEM_WEB_ASSETS_DIR}/viewer.js
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/index.html ${DEM_WEB_ASSETS_DIR}/index.html
  WORKING_DIRECTORY ${work}
  DEPENDS ${stamp} src/viewer.js index.html
  COMMENT "esbuild: the viewer's bundle")
add_custom_target(dem_web ALL DEPENDS ${DEM_WEB_ASSETS_DIR}/viewer.js ${DEM_WEB_ASSETS_DIR}/index.html)

# A synthetic 75,000-particle fragments log for measuring the page (scripts/viewer-bench).
add_executable(dem-viewer-bench-log bench/synthetic_fragments_log.cpp)
target_link_libraries(dem-viewer-bench-log PRIVATE dem_events)
