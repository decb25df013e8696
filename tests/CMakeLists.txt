# tests/: Catch2 (v2) tests, one executable per behaviour area, all sharing one main.
# Add a file with: dem_add_test(NAME dem_tests_xxx SOURCES test_xxx.cpp LIBS dem_xxx ...)
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(dem_catch_main OBJECT catch_main.cpp)
target_link_libraries(dem_catch_main PUBLIC Catch2::Catch2)

function(dem_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES} $<TARGET_OBJECTS:dem_catch_main>)
  target_link_libraries(${T_NAME} PRIVATE Catch2::Catch2 ${T_LIBS})
  # Tests that write files get a private scratch directory under the build tree.
  target_compile_definitions(${T_NAME} PRIVATE
    DEM_TEST_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch/${T_NAME}")
  catch_discover_tests(${T_NAME} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

dem_add_test(NAME dem_tests_log SOURCES test_log.cpp test_text_formats.cpp LIBS dem_events)
dem_add_test(NAME dem_tests_log_schema SOURCES test_log_schema.cpp LIBS dem_events)
target_compile_definitions(dem_tests_log_schema PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dem_add_test(NAME dem_tests_contact SOURCES test_contact_law.cpp test_contact_sweep.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_damping_energy SOURCES test_damping_energy.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_neighbour SOURCES test_neighbour.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_run_log SOURCES test_run_log.cpp LIBS dem_sim)

dem_add_test(NAME dem_tests_analysis
             SOURCES test_analysis_measures.cpp test_analysis_planted_log.cpp test_analyze_tool.cpp
                     test_sweep_headlines.cpp
             LIBS dem_analysis_lib dem_plot)
target_compile_definitions(dem_tests_analysis PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DEM_ANALYZE_EXE="$<TARGET_FILE:dem-analyze>")
add_dependencies(dem_tests_analysis dem-analyze)

dem_add_test(NAME dem_tests_replay SOURCES test_replay.cpp LIBS dem_replay_lib dem_plot)
target_compile_definitions(dem_tests_replay PRIVATE DEM_REPLAY_EXE="$<TARGET_FILE:dem-replay>")
add_dependencies(dem_tests_replay dem-replay)
dem_add_test(NAME dem_tests_bad_scenes SOURCES test_bad_scenes.cpp LIBS dem_sim)
target_compile_definitions(dem_tests_bad_scenes PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DEM_SIM_EXE="$<TARGET_FILE:dem-sim>")
add_dependencies(dem_tests_bad_scenes dem-sim)
# Tests of effects that can be compiled out (DEM_WITH_BONDS, DEM_WITH_CRUSHING) need them.
if(DEM_WITH_BONDS)
  dem_add_test(NAME dem_tests_bonds SOURCES test_bonds.cpp test_bonds_effect.cpp LIBS dem_sim)
endif()
if(DEM_WITH_BONDS AND DEM_WITH_CRUSHING)
  dem_add_test(NAME dem_tests_crushing SOURCES test_crushing.cpp test_crushing_modes.cpp test_crushing_load.cpp LIBS dem_sim)
  dem_add_test(NAME dem_tests_event_sourcing SOURCES test_event_sourcing.cpp LIBS dem_sim dem_replay_lib)
  dem_add_test(NAME dem_tests_stability SOURCES test_stability.cpp LIBS dem_sim)
  dem_add_test(NAME dem_tests_spatial_order SOURCES test_spatial_order.cpp LIBS dem_sim)
endif()
dem_add_test(NAME dem_tests_laws SOURCES test_laws.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_wall_materials SOURCES test_wall_materials.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_viscous_damping SOURCES test_viscous_damping.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_rolling_resistance SOURCES test_rolling_resistance.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_mass_scaling SOURCES test_mass_scaling.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_pluviation SOURCES test_pluviation.cpp LIBS dem_sim)
dem_add_test(NAME dem_tests_robust SOURCES test_kill_resume.cpp test_resume_refusals.cpp test_hostile_input.cpp
             LIBS dem_sim)
target_compile_definitions(dem_tests_robust PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DEM_SIM_EXE="$<TARGET_FILE:dem-sim>" DEM_ANALYZE_EXE="$<TARGET_FILE:dem-analyze>"
                           DEM_REPLAY_EXE="$<TARGET_FILE:dem-replay>")
add_dependencies(dem_tests_robust dem-sim dem-analyze dem-replay)
if(DEM_BUILD_BENCH)  # the conventions are checked on all four tools
  dem_add_test(NAME dem_tests_cli SOURCES test_cli.cpp LIBS dem_events)
  target_compile_definitions(dem_tests_cli PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEM_SIM_EXE="$<TARGET_FILE:dem-sim>"
                             DEM_ANALYZE_EXE="$<TARGET_FILE:dem-analyze>" DEM_REPLAY_EXE="$<TARGET_FILE:dem-replay>"
                             DEM_BENCH_EXE="$<TARGET_FILE:dem-bench>")
  add_dependencies(dem_tests_cli dem-sim dem-analyze dem-replay dem-bench)
endif()
dem_add_test(NAME dem_tests_scene_docs SOURCES test_scene_docs.cpp LIBS dem_sim)
target_compile_definitions(dem_tests_scene_docs PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dem_add_test(NAME dem_tests_packing_file SOURCES test_packing_file.cpp LIBS dem_sim)
if(DEM_WITH_CRUSHING)  # the resume case crushes grains of two materials
  dem_add_test(NAME dem_tests_materials SOURCES test_materials.cpp LIBS dem_sim)
endif()
if(DEM_WITH_BONDS AND DEM_WITH_CRUSHING)  # the export test's run crushes bonded grains
  dem_add_test(NAME dem_tests_export SOURCES test_export.cpp LIBS dem_export)
  target_compile_definitions(dem_tests_export PRIVATE DEM_SIM_EXE="$<TARGET_FILE:dem-sim>")
  add_dependencies(dem_tests_export dem-sim)
endif()

dem_add_test(NAME dem_tests_html_viewer SOURCES test_html_viewer.cpp test_viewer_server.cpp
             LIBS dem_replay_html PkgConfig::HTTPLIB)
target_compile_definitions(dem_tests_html_viewer PRIVATE DEM_REPLAY_EXE="$<TARGET_FILE:dem-replay>")
add_dependencies(dem_tests_html_viewer dem-replay)

# The browser viewer (dem-replay --html, web/) in a real browser: a small run with crushes and
# bond breaks (tests/scenes/viewer-bonded.toml), its page, then web/test/viewer.test.mjs in
# headless Chromium. Only where Chromium is installed (scripts/install-deps installs it).
find_program(DEM_CHROMIUM chromium)
find_program(DEM_NODE node)
if(DEM_BUILD_WEB AND DEM_CHROMIUM AND DEM_NODE)
  set(viewer_dir ${CMAKE_CURRENT_BINARY_DIR}/scratch/viewer)
  file(MAKE_DIRECTORY ${viewer_dir})
  add_test(NAME viewer_run COMMAND ${CMAKE_COMMAND} -E env OMP_WAIT_POLICY=passive
           $<TARGET_FILE:dem-sim> run ${PROJECT_SOURCE_DIR}/tests/scenes/viewer-bonded.toml --out ${viewer_dir}/run.db
           --force --threads 1 --quiet)
  add_test(NAME viewer_page COMMAND dem-replay ${viewer_dir}/run.db --html ${viewer_dir}/page)
  add_test(NAME viewer_browser COMMAND ${DEM_NODE} --test --test-reporter=spec ${PROJECT_SOURCE_DIR}/web/test/viewer.test.mjs)
  set_tests_properties(viewer_run PROPERTIES FIXTURES_SETUP viewer_log)
  set_tests_properties(viewer_page PROPERTIES FIXTURES_REQUIRED viewer_log FIXTURES_SETUP viewer_page)
  set_tests_properties(viewer_browser PROPERTIES FIXTURES_REQUIRED viewer_page TIMEOUT 300
                       ENVIRONMENT "CHROMIUM=${DEM_CHROMIUM};DEM_VIEWER_LOG=${viewer_dir}/run.db;DEM_VIEWER_PAGE=${viewer_dir}/page")
else()
  # Reported by ctest as skipped, with the reason, rather than silently left out.
  set(why "chromium, node or the page (DEM_BUILD_WEB) missing: the viewer's browser tests are skipped (scripts/install-deps installs them)")
  message(STATUS "${why}")
  add_test(NAME viewer_browser COMMAND sh -c "echo '${why}'; exit 77")
  set_tests_properties(viewer_browser PROPERTIES SKIP_RETURN_CODE 77)
endif()
dem_add_test(NAME dem_tests_scene_overrides SOURCES test_scene_overrides.cpp LIBS dem_sim)
target_compile_definitions(dem_tests_scene_overrides PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DEM_SIM_EXE="$<TARGET_FILE:dem-sim>")
add_dependencies(dem_tests_scene_overrides dem-sim)
dem_add_test(NAME dem_tests_sweep SOURCES test_sweep.cpp LIBS dem_sim)
target_compile_definitions(dem_tests_sweep PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DEM_SIM_EXE="$<TARGET_FILE:dem-sim>" DEM_ANALYZE_EXE="$<TARGET_FILE:dem-analyze>")
add_dependencies(dem_tests_sweep dem-sim dem-analyze)
dem_add_test(NAME dem_tests_sweep_emit SOURCES test_sweep_emit.cpp LIBS dem_events)
target_compile_definitions(dem_tests_sweep_emit PRIVATE DEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DEM_SIM_EXE="$<TARGET_FILE:dem-sim>")
add_dependencies(dem_tests_sweep_emit dem-sim)
# The sweep's Slurm array submitted to a real single-node Slurm it starts (about a minute); label
# "slurm" (`ctest -LE slurm` leaves it out), skipped with its reason where no Slurm can run.
add_test(NAME slurm_array COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_array.sh $<TARGET_FILE:dem-sim>
         $<TARGET_FILE:dem-analyze> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/scratch/slurm_array)
set_tests_properties(slurm_array PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 420)
# scripts/reproduce's layout (one sweep a paper scene, points by sample seed) as the report
# scripts read it, on a planted ensemble.
add_test(NAME reproduce_layout COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_layout.py ${PROJECT_SOURCE_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/scratch/reproduce_layout)
