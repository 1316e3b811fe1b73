# Render regression tests (label render): each entry renders the fixed generated frame through
# one view of `hmr render`, headless (DISPLAY unset), and compares it with its baseline PNG in
# baselines/ by a tolerance (render_compare.cpp). A missing baseline fails and is written.
set(HMR_RENDER_DATA ${CMAKE_CURRENT_BINARY_DIR}/data)
set(HMR_RENDER_BASELINES ${CMAKE_CURRENT_SOURCE_DIR}/baselines)
add_executable(render_fixture render_fixture.cpp)
target_link_libraries(render_fixture PRIVATE hmr::scene hmr::sim hmr_plugins nlohmann_json::nlohmann_json hmr_malloc hmr_warnings)
target_compile_definitions(render_fixture PRIVATE HMR_TEST_MODEL="${HMR_DEFAULT_MODEL_PATH}")
add_executable(render_compare render_compare.cpp)
target_link_libraries(render_compare PRIVATE hmr::widgets hmr_warnings)
add_dependencies(render_compare hmr)

add_test(NAME Render.Fixture COMMAND render_fixture ${HMR_RENDER_DATA})
set_tests_properties(Render.Fixture PROPERTIES LABELS render FIXTURES_SETUP render_data)
set(HMR_RENDER_FRAME ${HMR_RENDER_DATA}/scene/frame_000000.pcd)

# hmr_render_test(NAME ARGS...): `hmr render FRAME --results ... ARGS` against baselines/NAME.png.
function(hmr_render_test name)
  add_test(NAME Render.${name}
           COMMAND render_compare ${HMR_RENDER_BASELINES}/${name}.png -- $<TARGET_FILE:hmr> render
                   ${HMR_RENDER_FRAME} --results ${HMR_RENDER_DATA}/results --quiet ${ARGN})
  set_tests_properties(Render.${name} PROPERTIES LABELS render FIXTURES_REQUIRED render_data)
endfunction()
# hmr_render_bad_input(NAME MESSAGE ARGS...): `hmr render ARGS` exits with 2 and one line.
function(hmr_render_bad_input name message)
  add_test(NAME Render.BadInput.${name}
           COMMAND render_compare --expect-exit 2 --expect-message ${message} -- $<TARGET_FILE:hmr>
                   render ${ARGN})
  set_tests_properties(Render.BadInput.${name} PROPERTIES LABELS render FIXTURES_REQUIRED render_data)
endfunction()

hmr_render_test(scene_height --view scene --size 960x540)
hmr_render_test(scene_segment_top --view scene --size 960x540 --camera top --colour segment --no-meshes)
hmr_render_test(person --view person --person 2 --size 900x420)
hmr_render_test(mpere --view mpere --person 1 --size 800x520)
hmr_render_test(person_confidence --view person --person 1 --colour confidence --no-meshes --size 900x420 --point-size 6)
hmr_render_test(mpere_edges --view mpere --person 1 --size 800x520 --mpere-edges)
hmr_render_test(sheet --view sheet --size 1280x720 --colour range)

hmr_render_bad_input(MissingFile "no such file" ${HMR_RENDER_DATA}/missing.pcd --out x.png)
hmr_render_bad_input(UnknownView "--view 'front'" ${HMR_RENDER_FRAME} --results ${HMR_RENDER_DATA}/results --view front --out x.png)
hmr_render_bad_input(PersonNotInFrame "--person 99: no such person" ${HMR_RENDER_FRAME} --results ${HMR_RENDER_DATA}/results --view person --person 99 --out x.png)
hmr_render_bad_input(BadSize "--size '12'" ${HMR_RENDER_FRAME} --results ${HMR_RENDER_DATA}/results --size 12 --out x.png)

# hmr-view smoke tests: under xvfb-run, 3 frames of the fixture (advancing every frame, and at
# the sensor rate), the screenshot against the baseline (a looser fraction: the panel prints
# timings).
find_program(HMR_XVFB_RUN xvfb-run)
if(HMR_XVFB_RUN AND TARGET hmr-view)
  add_test(NAME Render.ViewSmoke
           COMMAND render_compare ${HMR_RENDER_BASELINES}/view.png --keep-display --fraction 0.01 --
                   ${HMR_XVFB_RUN} -a -s "-screen 0 1280x720x24" $<TARGET_FILE:hmr-view>
                   ${HMR_RENDER_DATA}/scene --results ${HMR_RENDER_DATA}/results --frames 3)
  set_tests_properties(Render.ViewSmoke PROPERTIES LABELS render FIXTURES_REQUIRED render_data)
  add_test(NAME Render.ViewRealtime
           COMMAND render_compare ${HMR_RENDER_BASELINES}/view.png --keep-display --fraction 0.01 --
                   ${HMR_XVFB_RUN} -a -s "-screen 0 1280x720x24" $<TARGET_FILE:hmr-view>
                   ${HMR_RENDER_DATA}/scene --results ${HMR_RENDER_DATA}/results --frames 3 --realtime)
  set_tests_properties(Render.ViewRealtime PROPERTIES LABELS render FIXTURES_REQUIRED render_data)
  # Both write view.actual.png beside the baseline: one at a time.
  set_tests_properties(Render.ViewSmoke Render.ViewRealtime PROPERTIES RESOURCE_LOCK view_actual_png)
endif()

# Scatter charts (the studio's failure panel, hmr eval --plot).
add_executable(test_chart chart_test.cpp)
target_link_libraries(test_chart PRIVATE hmr::widgets GTest::gtest GTest::gtest_main hmr_warnings)
gtest_discover_tests(test_chart PROPERTIES LABELS render DISCOVERY_TIMEOUT 60)
