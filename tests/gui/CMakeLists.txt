# GUI tests (label gui): the real hmr-studio window under Xvfb (Qt's offscreen platform gives no
# usable surface here), on the render tests' generated frame and results (fixture render_data).
find_program(HMR_XVFB_RUN xvfb-run)
if(NOT HMR_XVFB_RUN OR NOT TARGET hmr_studio)
  message(STATUS "xvfb-run or hmr-studio missing: the GUI tests are not built")
  return()
endif()
find_package(Qt5 COMPONENTS Widgets Test REQUIRED)
add_executable(test_studio_gui studio_gui_test.cpp)
target_link_libraries(test_studio_gui PRIVATE hmr_studio hmr::sim Qt5::Test GTest::gtest hmr_malloc hmr_warnings)
target_compile_definitions(test_studio_gui PRIVATE HMR_GUI_DATA="${CMAKE_BINARY_DIR}/tests/render/data"
                           HMR_TEST_MODEL="${HMR_DEFAULT_MODEL_PATH}"
                           HMR_TEST_PRIOR="${CMAKE_SOURCE_DIR}/resources/pose_prior.npz"
                           HMR_TEST_RESOURCES="${CMAKE_SOURCE_DIR}/resources")
set(net_case "")
if(TARGET hmr_network_body)
  set(net_case TheLearnedEngineReconstructsAFrameWithoutResults)
endif()
# One ctest entry per case (gtest discovery would start Qt without a display).
foreach(name OpenSelectDragRefitUndoRedoDeleteAddSaveReload QuickEditsOnTwoPersonsUndoOneAtATime
             AutosaveWritesARecoveryFileThatRestores
             CorruptProjectGivesAClearMessageAndChangesNothing
             FrameWithoutResultsIsReconstructedOnAWorkerWhileTheWindowRuns
             FailurePanelListsPersonsAndAChartClickSelectsOne LoadEveryFrameRunsOnAWorkerAndFillsThePanel
             LevelSliderShowsTheStoredHierarchyLevels ExportsPersonsMetricsAndViewImages
             RightClickOnASetJointResetsIt TracksPropagateKeyframesSplitMergeSmoothUndoAndExport ${net_case})
  add_test(NAME StudioGui.${name}
           COMMAND ${HMR_XVFB_RUN} -a -s "-screen 0 1400x900x24" $<TARGET_FILE:test_studio_gui>
                   --gtest_filter=StudioGui.${name})
  set_tests_properties(StudioGui.${name} PROPERTIES LABELS gui FIXTURES_REQUIRED render_data
                       ENVIRONMENT "XDG_CONFIG_HOME=${CMAKE_CURRENT_BINARY_DIR}/config;XDG_DATA_HOME=${CMAKE_CURRENT_BINARY_DIR}/data"
                       TIMEOUT 600)
endforeach()
# hmr-studio INPUT --screenshot: opens, renders, saves the window, exits.
add_test(NAME StudioGui.ScreenshotSmoke
         COMMAND ${HMR_XVFB_RUN} -a -s "-screen 0 1400x900x24" $<TARGET_FILE:hmr-studio>
                 ${CMAKE_BINARY_DIR}/tests/render/data/scene --results ${CMAKE_BINARY_DIR}/tests/render/data/results
                 --screenshot ${CMAKE_CURRENT_BINARY_DIR}/smoke.png --restore no
                 --recovery ${CMAKE_CURRENT_BINARY_DIR}/smoke_recovery.json)
set_tests_properties(StudioGui.ScreenshotSmoke PROPERTIES LABELS gui FIXTURES_REQUIRED render_data
                     PASS_REGULAR_EXPRESSION "wrote .*smoke.png" TIMEOUT 300)
# Scripted runs never wait on a dialog: a missing input or a corrupt project prints the error
# and exits 1 (a modal box would hang until the timeout).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/corrupt_project.json "{\"format\": \"hmr-studio-project\", \"vers")
foreach(case "missing;${CMAKE_CURRENT_BINARY_DIR}/no/such/scene;no/such/scene"
             "corrupt;--project;${CMAKE_CURRENT_BINARY_DIR}/corrupt_project.json;corrupt_project.json")
  list(GET case 0 name)
  list(POP_FRONT case)
  list(POP_BACK case expect)
  string(JOIN " " args ${case})
  add_test(NAME StudioGui.ScreenshotFailsWithoutADialog_${name}
           COMMAND sh -c "${HMR_XVFB_RUN} -a -s '-screen 0 1400x900x24' $<TARGET_FILE:hmr-studio> ${args} --screenshot ${CMAKE_CURRENT_BINARY_DIR}/never.png --restore no --recovery ${CMAKE_CURRENT_BINARY_DIR}/never_recovery.json 2>&1; echo exit=$?")
  set_tests_properties(StudioGui.ScreenshotFailsWithoutADialog_${name} PROPERTIES LABELS gui
                       PASS_REGULAR_EXPRESSION "hmr-studio: error: .*${expect}.*exit=1" TIMEOUT 90)
endforeach()
