include(GoogleTest)

# Stage tests see the core's internal headers: each stage is tested on its own.
file(GLOB RILIEVO_NATIVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/test_*.cpp)

# Preloaded by the out-of-memory tests: allocations above a size fail as on a smaller machine.
add_library(rilievo_large_allocations_fail SHARED native/large_allocations_fail.cpp)
add_executable(rilievo_tests ${RILIEVO_NATIVE_TESTS})
target_include_directories(rilievo_tests PRIVATE ${PROJECT_SOURCE_DIR}/native/src ${CMAKE_CURRENT_SOURCE_DIR}/native)
target_link_libraries(rilievo_tests PRIVATE rilievo_core GTest::gtest_main rilievo_cholmod CGAL::CGAL PNG::PNG)
target_compile_definitions(rilievo_tests PRIVATE
  RILIEVO_CLI="$<TARGET_FILE:rilievo>"
  RILIEVO_LARGE_ALLOCATIONS_FAIL="$<TARGET_FILE:rilievo_large_allocations_fail>"
  RILIEVO_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes"
  RILIEVO_SHARED_VIEWS="${CMAKE_CURRENT_SOURCE_DIR}/data/shared_views.json")
add_dependencies(rilievo_tests rilievo rilievo_large_allocations_fail)
if(OpenMP_CXX_FOUND)
  target_link_libraries(rilievo_tests PRIVATE OpenMP::OpenMP_CXX)  # the thread tests set the team size
endif()
if(RILIEVO_SANITIZE MATCHES "address")
  target_compile_definitions(rilievo_tests PRIVATE RILIEVO_ADDRESS_SANITIZER)
endif()
gtest_discover_tests(rilievo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(RILIEVO_BUILD_PYTHON)
  # The add-on in both Blenders, headless. A missing Blender fails these tests: it never skips.
  find_program(BLENDER_EXECUTABLE blender)
  if(NOT BLENDER_EXECUTABLE)
    set(BLENDER_EXECUTABLE blender)
  endif()
  set(RILIEVO_BPY_PYTHON "${PROJECT_BINARY_DIR}/venv/bin/python" CACHE FILEPATH
      "A Python with the bpy 4.5 module (scripts/test.sh makes this venv)")
  set(RILIEVO_HEADLESS ${CMAKE_CURRENT_SOURCE_DIR}/blender/run_headless.sh)
  set(RILIEVO_ADDON_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/blender/addon_tests.py)
  add_test(NAME Blender34.Addon
           COMMAND ${RILIEVO_HEADLESS} blender ${BLENDER_EXECUTABLE} ${RILIEVO_ADDON_TESTS}
                   --zip ${PROJECT_BINARY_DIR}/rilievo_addon.zip --samples ${PROJECT_SOURCE_DIR}/blend_samples)
  add_test(NAME Bpy45.Addon
           COMMAND ${RILIEVO_HEADLESS} bpy ${RILIEVO_BPY_PYTHON} ${RILIEVO_ADDON_TESTS}
                   --package ${PROJECT_BINARY_DIR}/addon --samples ${PROJECT_SOURCE_DIR}/blend_samples)
  set_tests_properties(Blender34.Addon Bpy45.Addon PROPERTIES TIMEOUT 600 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed")
  # Preloaded so the out-of-memory check can make large allocations fail (nothing changes until it
  # asks). Not into Debian's Blender 3.4, whose jemalloc cannot start under another malloc.
  set_tests_properties(Bpy45.Addon PROPERTIES ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:rilievo_large_allocations_fail>")
endif()

if(RILIEVO_BUILD_PYTHON)
  # The real UI under Xvfb: the panel's Make Relief, run the way a click runs it, and a screenshot.
  add_test(NAME Blender34.Gui
           COMMAND xvfb-run -a -s "-screen 0 1600x1000x24"
                   env -u PYENV_VERSION PATH=/usr/local/bin:/usr/bin:/bin
                   ${BLENDER_EXECUTABLE} --factory-startup --enable-event-simulate
                   ${PROJECT_SOURCE_DIR}/blend_samples/suzanne.blend
                   --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/gui_test.py --
                   --zip ${PROJECT_BINARY_DIR}/rilievo_addon.zip --screenshot ${PROJECT_BINARY_DIR}/gui_screenshot.png)
  set_tests_properties(Blender34.Gui PROPERTIES TIMEOUT 600 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed;Traceback"
                       ENVIRONMENT "BLENDER_USER_SCRIPTS=${PROJECT_BINARY_DIR}/gui_user/scripts;BLENDER_USER_CONFIG=${PROJECT_BINARY_DIR}/gui_user/config")
endif()

if(RILIEVO_BUILD_PYTHON AND RILIEVO_SANITIZE MATCHES "thread")
  # scripts/tsan.sh: Python's main with ThreadSanitizer's runtime, to run the module built with it.
  find_package(Python ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR} EXACT REQUIRED COMPONENTS Development.Embed)
  add_executable(rilievo_tsan_python tsan/python_main.cpp)
  target_link_libraries(rilievo_tsan_python PRIVATE Python::Python)
endif()

if(RILIEVO_BUILD_PYTHON)
  # The module's contract, with pytest from the same venv, on Debian's Python 3.11.
  add_test(NAME Python.Module COMMAND ${RILIEVO_BPY_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 300
                       ENVIRONMENT "RILIEVO_MODULE_DIR=${PROJECT_BINARY_DIR}/addon/rilievo;RILIEVO_LARGE_ALLOCATIONS_FAIL=$<TARGET_FILE:rilievo_large_allocations_fail>")
endif()
