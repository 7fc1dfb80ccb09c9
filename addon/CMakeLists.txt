# Stages the add-on package in the build tree (sources + the compiled module) and zips it for
# Edit > Preferences > Add-ons > Install. Nothing is written into the source tree.
set(RILIEVO_ADDON_STAGE ${PROJECT_BINARY_DIR}/addon/rilievo)
set(RILIEVO_ADDON_ZIP ${PROJECT_BINARY_DIR}/rilievo_addon.zip)
file(GLOB RILIEVO_ADDON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rilievo/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/rilievo/blender_manifest.toml)

add_custom_command(
  OUTPUT ${RILIEVO_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${RILIEVO_ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${RILIEVO_ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} -E copy ${RILIEVO_ADDON_SOURCES} ${RILIEVO_ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:_rilievo> ${RILIEVO_ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} -E rm -f ${RILIEVO_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E chdir ${PROJECT_BINARY_DIR}/addon ${CMAKE_COMMAND} -E tar cf ${RILIEVO_ADDON_ZIP} --format=zip rilievo
  DEPENDS _rilievo ${RILIEVO_ADDON_SOURCES}
  COMMENT "Packaging the Blender add-on: ${RILIEVO_ADDON_ZIP}")
add_custom_target(rilievo_addon ALL DEPENDS ${RILIEVO_ADDON_ZIP})
