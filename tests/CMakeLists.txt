include(GoogleTest)

# Stage tests see the core's internal headers: each stage is tested on its own.
file(GLOB RILIEVO_NATIVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/test_*.cpp)
add_executable(rilievo_tests ${RILIEVO_NATIVE_TESTS})
target_include_directories(rilievo_tests PRIVATE ${PROJECT_SOURCE_DIR}/native/src ${CMAKE_CURRENT_SOURCE_DIR}/native)
target_link_libraries(rilievo_tests PRIVATE rilievo_core GTest::gtest_main rilievo_cholmod)
target_compile_definitions(rilievo_tests PRIVATE
  RILIEVO_CLI="$<TARGET_FILE:rilievo>"
  RILIEVO_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes"
  RILIEVO_SHARED_VIEWS="${CMAKE_CURRENT_SOURCE_DIR}/data/shared_views.json")
add_dependencies(rilievo_tests rilievo)
gtest_discover_tests(rilievo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
