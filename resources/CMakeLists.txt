# The default body model, OpenBody, derived from the MakeHuman assets at build time and cached
# in the build tree: it is rebuilt only when an asset file or the body library changes.
set(HMR_DEFAULT_MODEL_PATH ${CMAKE_BINARY_DIR}/resources/openbody.npz)
set(HMR_DEFAULT_MODEL_PATH ${HMR_DEFAULT_MODEL_PATH} PARENT_SCOPE)
if(NOT EXISTS "${HMR_MAKEHUMAN_DIR}/3dobjs/base.obj")
  message(FATAL_ERROR "MakeHuman assets not found at '${HMR_MAKEHUMAN_DIR}' (need 3dobjs/base.obj). "
                      "The default body model is built from them: configure with -DHMR_MAKEHUMAN_DIR=DIR.")
endif()
file(GLOB_RECURSE HMR_MAKEHUMAN_INPUTS CONFIGURE_DEPENDS
     ${HMR_MAKEHUMAN_DIR}/3dobjs/*.obj ${HMR_MAKEHUMAN_DIR}/mesh_metadata/*
     ${HMR_MAKEHUMAN_DIR}/rigs/standard/*game_engine.json ${HMR_MAKEHUMAN_DIR}/targets/macrodetails/*)
add_custom_command(
  OUTPUT ${HMR_DEFAULT_MODEL_PATH}
  COMMAND hmr build-model --quiet --assets ${HMR_MAKEHUMAN_DIR} --out ${HMR_DEFAULT_MODEL_PATH}
  DEPENDS ${HMR_MAKEHUMAN_INPUTS} hmr_body
  COMMENT "Building the OpenBody body model from ${HMR_MAKEHUMAN_DIR}"
  VERBATIM)
add_custom_target(openbody ALL DEPENDS ${HMR_DEFAULT_MODEL_PATH})
