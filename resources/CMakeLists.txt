# The default body model, OpenBody, ships as resources/openbody.npz, so a clone without the
# MakeHuman assets works. `hmr build-model --assets ../shared/makehuman --out
# resources/openbody.npz` made it; the test Cli.BuildModelReproducesTheShippedModel checks
# that the command still makes the same bytes from the assets when they are present (rerun it
# after changing the body builder).
set(HMR_DEFAULT_MODEL_PATH ${CMAKE_CURRENT_SOURCE_DIR}/openbody.npz)
set(HMR_DEFAULT_MODEL_PATH ${HMR_DEFAULT_MODEL_PATH} PARENT_SCOPE)
if(NOT EXISTS "${HMR_MAKEHUMAN_DIR}/3dobjs/base.obj")
  message(STATUS "MakeHuman assets not found at '${HMR_MAKEHUMAN_DIR}': the shipped OpenBody "
                 "model is used; tests that need the assets or the motion clips skip")
endif()

# cmake --install: the programs find these in PREFIX/share/lidar-hmr-studio (app/common's
# resolveResource), so an installed hmr demo or hmr-studio needs no source tree.
install(FILES openbody.npz pose_prior.npz person_verifier.json lidar_hmr.pt train.json train_small.json
              README.md
        DESTINATION share/lidar-hmr-studio)
install(DIRECTORY sensors DESTINATION share/lidar-hmr-studio)
