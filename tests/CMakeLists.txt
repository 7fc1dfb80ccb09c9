include(GoogleTest)

# Stage tests see the core's internal headers: each stage is tested on its own.
file(GLOB RILIEVO_NATIVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/test_*.cpp)
if(RILIEVO_SANITIZE MATCHES "thread")
  # scripts/tsan.sh runs only the tests whose code runs on several threads: the files that hold
  # them are all it builds (it checks that each test it names is there).
  list(FILTER RILIEVO_NATIVE_TESTS INCLUDE REGEX "/test_(threads|errors|parts_solver|pipeline|lean_surface)\\.cpp$")
endif()

# Preloaded by the out-of-memory tests: allocations above a size fail as on a smaller machine.
add_library(rilievo_large_allocations_fail SHARED native/large_allocations_fail.cpp)
add_executable(rilievo_tests ${RILIEVO_NATIVE_TESTS})
target_include_directories(rilievo_tests PRIVATE ${PROJECT_SOURCE_DIR}/native/src ${CMAKE_CURRENT_SOURCE_DIR}/native)
target_link_libraries(rilievo_tests PRIVATE rilievo_core GTest::gtest_main rilievo_cholmod CGAL::CGAL PNG::PNG rilievo_lib3mf)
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
  # What a user installs, from scripts/package.sh's DIR (scripts/test.sh gives it): Blender 3.4
  # installs the self-contained legacy zip, the bpy modules the extension zip from disk, each into a
  # clean user folder; without a DIR, the build tree's zip and package (Debian's libraries).
  set(RILIEVO_PACKAGE_DIR "" CACHE PATH "scripts/package.sh's output to test (the wheels and the extension)")
  set(RILIEVO_PYTHON313 "" CACHE FILEPATH "A CPython 3.13 for the cp313 wheel's tests (empty: they skip, saying so)")
  set(RILIEVO_BPY52_PYTHON "" CACHE FILEPATH "A Python with the bpy 5.2 module (empty: its tests skip, saying so)")
  set(RILIEVO_EXTENSION ${RILIEVO_PACKAGE_DIR}/rilievo-${PROJECT_VERSION}-linux_x64.zip)
  set(RILIEVO_SAMPLES --samples ${PROJECT_SOURCE_DIR}/blend_samples)
  if(RILIEVO_PACKAGE_DIR)
    add_test(NAME Blender34.Addon COMMAND ${RILIEVO_HEADLESS} blender ${BLENDER_EXECUTABLE} ${RILIEVO_ADDON_TESTS}
             --zip ${RILIEVO_PACKAGE_DIR}/rilievo_addon-${PROJECT_VERSION}-legacy-linux_x64.zip --self-contained ${RILIEVO_SAMPLES})
    add_test(NAME Bpy45.Addon COMMAND ${RILIEVO_HEADLESS} bpy ${RILIEVO_BPY_PYTHON} ${RILIEVO_ADDON_TESTS}
                                      --extension ${RILIEVO_EXTENSION} --self-contained ${RILIEVO_SAMPLES})
  else()
    add_test(NAME Blender34.Addon COMMAND ${RILIEVO_HEADLESS} blender ${BLENDER_EXECUTABLE} ${RILIEVO_ADDON_TESTS}
                                          --zip ${PROJECT_BINARY_DIR}/rilievo_addon.zip ${RILIEVO_SAMPLES})
    add_test(NAME Bpy45.Addon COMMAND ${RILIEVO_HEADLESS} bpy ${RILIEVO_BPY_PYTHON} ${RILIEVO_ADDON_TESTS}
                                      --package ${PROJECT_BINARY_DIR}/addon ${RILIEVO_SAMPLES})
  endif()
  set_tests_properties(Blender34.Addon Bpy45.Addon PROPERTIES TIMEOUT 600 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed")
  # scene.blend and its perspective relief rendered by Cycles, their silhouettes compared; the
  # pictures stay in build/scene_render/ to be looked at.
  add_test(NAME Blender34.SceneRender COMMAND ${RILIEVO_HEADLESS} blender ${BLENDER_EXECUTABLE}
           ${CMAKE_CURRENT_SOURCE_DIR}/blender/scene_render.py --zip ${PROJECT_BINARY_DIR}/rilievo_addon.zip
           ${RILIEVO_SAMPLES} --out ${PROJECT_BINARY_DIR}/scene_render)
  set_tests_properties(Blender34.SceneRender PROPERTIES TIMEOUT 600 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed")
  # Preloaded so the out-of-memory check can make large allocations fail (nothing changes until it
  # asks). Not into Debian's Blender 3.4, whose jemalloc cannot start under another malloc.
  set(RILIEVO_FAILING_ALLOCATIONS "LD_PRELOAD=$<TARGET_FILE:rilievo_large_allocations_fail>")
  set_tests_properties(Bpy45.Addon PROPERTIES ENVIRONMENT "${RILIEVO_FAILING_ALLOCATIONS}")

  if(RILIEVO_PACKAGE_DIR)
    set(RILIEVO_PACKAGE_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/package)
    # A test that cannot run here says why and counts as skipped (exit 77), never passes silently.
    macro(rilievo_skipped name why)
      add_test(NAME ${name} COMMAND sh -c "echo 'SKIPPED: ${why}'; exit 77")
      set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
    endmacro()
    add_test(NAME Package.Wheel311
             COMMAND ${RILIEVO_PACKAGE_TESTS}/run_wheel_tests.sh /usr/bin/python3 ${RILIEVO_PACKAGE_DIR} cp311
                     ${PROJECT_BINARY_DIR}/wheel-test-cp311)
    # rilievo-batch with the batch extra (Dask distributed from PyPI): once, on the cp311 wheel.
    add_test(NAME Package.Batch311
             COMMAND ${RILIEVO_PACKAGE_TESTS}/run_wheel_tests.sh /usr/bin/python3 ${RILIEVO_PACKAGE_DIR} cp311
                     ${PROJECT_BINARY_DIR}/wheel-batch-cp311 batch)
    add_test(NAME Bpy45.Validate COMMAND ${RILIEVO_PACKAGE_TESTS}/validate_extension.sh ${RILIEVO_BPY_PYTHON} ${RILIEVO_EXTENSION})
    if(RILIEVO_PYTHON313)
      add_test(NAME Package.Wheel313
               COMMAND ${RILIEVO_PACKAGE_TESTS}/run_wheel_tests.sh ${RILIEVO_PYTHON313} ${RILIEVO_PACKAGE_DIR} cp313
                       ${PROJECT_BINARY_DIR}/wheel-test-cp313)
    else()
      rilievo_skipped(Package.Wheel313 "no CPython 3.13 on this machine (scripts/python313.sh found none), so no cp313 wheel")
    endif()
    if(RILIEVO_BPY52_PYTHON)
      add_test(NAME Bpy52.Addon COMMAND ${RILIEVO_HEADLESS} bpy ${RILIEVO_BPY52_PYTHON} ${RILIEVO_ADDON_TESTS}
                                        --extension ${RILIEVO_EXTENSION} --self-contained ${RILIEVO_SAMPLES})
      set_tests_properties(Bpy52.Addon PROPERTIES TIMEOUT 600 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed"
                           ENVIRONMENT "${RILIEVO_FAILING_ALLOCATIONS}")
      add_test(NAME Bpy52.Validate COMMAND ${RILIEVO_PACKAGE_TESTS}/validate_extension.sh ${RILIEVO_BPY52_PYTHON} ${RILIEVO_EXTENSION})
    else()
      rilievo_skipped(Bpy52.Addon "no bpy 5.2 venv: it needs a CPython 3.13 (scripts/python313.sh found none)")
      rilievo_skipped(Bpy52.Validate "no bpy 5.2 venv: it needs a CPython 3.13 (scripts/python313.sh found none)")
    endif()
    set_tests_properties(Package.Wheel311 Package.Wheel313 Package.Batch311 PROPERTIES TIMEOUT 600 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed"
                         ENVIRONMENT "RILIEVO_LARGE_ALLOCATIONS_FAIL=$<TARGET_FILE:rilievo_large_allocations_fail>")
  endif()
endif()

if(RILIEVO_BUILD_PYTHON)
  # The report's mNA and front_visible_kept against Blender's own vertex normals and ray casts,
  # measured again from the files the CLI wrote (the shared meshes too, when they are there).
  add_test(NAME Bpy45.Measures
           COMMAND ${RILIEVO_HEADLESS} bpy ${RILIEVO_BPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/blender/independent_measures.py
                   --cli $<TARGET_FILE:rilievo> --shapes $<TARGET_FILE:rilievo_shapes>
                   --meshes ${PROJECT_SOURCE_DIR}/../shared/meshes --views ${CMAKE_CURRENT_SOURCE_DIR}/data/shared_views.json
                   --alpha 0.35 0.7)
  set_tests_properties(Bpy45.Measures PROPERTIES TIMEOUT 900 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed")
  # The same, seen in perspective from an eye two diagonals away: rays cast towards the eye.
  add_test(NAME Bpy45.MeasuresFromAnEye
           COMMAND ${RILIEVO_HEADLESS} bpy ${RILIEVO_BPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/blender/independent_measures.py
                   --cli $<TARGET_FILE:rilievo> --shapes $<TARGET_FILE:rilievo_shapes>
                   --meshes ${PROJECT_SOURCE_DIR}/../shared/meshes --views ${CMAKE_CURRENT_SOURCE_DIR}/data/shared_views.json
                   --alpha 0.35 --eye-distance 2)
  set_tests_properties(Bpy45.MeasuresFromAnEye PROPERTIES TIMEOUT 900 FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed")
endif()

if(RILIEVO_BUILD_PYTHON)
  # The real UI under Xvfb (Blender 3.4 with a window on SAMPLE, running SCRIPT, its screenshot
  # to SHOT), in a user folder of its own.
  function(rilievo_window_test name sample script shot timeout)
    add_test(NAME ${name}
             COMMAND xvfb-run -a -s "-screen 0 1600x1000x24"
                     env -u PYENV_VERSION PATH=/usr/local/bin:/usr/bin:/bin
                     ${BLENDER_EXECUTABLE} --factory-startup --enable-event-simulate
                     ${PROJECT_SOURCE_DIR}/blend_samples/${sample}
                     --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/${script} --
                     --zip ${PROJECT_BINARY_DIR}/rilievo_addon.zip --screenshot ${PROJECT_BINARY_DIR}/${shot})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} FAIL_REGULAR_EXPRESSION "[1-9][0-9]* failed;Traceback"
                         ENVIRONMENT "BLENDER_USER_SCRIPTS=${PROJECT_BINARY_DIR}/${name}_user/scripts;BLENDER_USER_CONFIG=${PROJECT_BINARY_DIR}/${name}_user/config")
  endfunction()
  # The panel's Make Relief, run the way a click runs it, and screenshots; then four long runs
  # ended early (one of which runs to its end) drawn by software GL: minutes on a loaded machine.
  rilievo_window_test(Blender34.Gui suzanne.blend gui_test.py gui_screenshot.png 900)
  # scene.blend's four objects made into one perspective relief from the panel, and a screenshot
  # of the reliefs in the camera's view.
  rilievo_window_test(Blender34.GuiScene scene.blend gui_scene.py gui_scene.png 600)
endif()

if(RILIEVO_BUILD_PYTHON AND RILIEVO_SANITIZE MATCHES "thread")
  # scripts/tsan.sh: Python's main with ThreadSanitizer's runtime, to run the module built with it.
  find_package(Python ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR} EXACT REQUIRED COMPONENTS Development.Embed)
  add_executable(rilievo_tsan_python tsan/python_main.cpp)
  target_link_libraries(rilievo_tsan_python PRIVATE Python::Python)
endif()

if(RILIEVO_BUILD_PYTHON)
  # docs/cli.md's parameter reference is the table's (scripts/parameter_reference.py writes it).
  add_test(NAME Docs.ParameterReference
           COMMAND ${RILIEVO_BPY_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/parameter_reference.py --check
                   ${PROJECT_SOURCE_DIR}/docs/cli.md)
  set_tests_properties(Docs.ParameterReference PROPERTIES ENVIRONMENT "RILIEVO_MODULE_DIR=${PROJECT_BINARY_DIR}/addon/rilievo")
endif()

if(RILIEVO_BUILD_PYTHON)
  # The module's contract, with pytest from the same venv, on Debian's Python 3.11.
  add_test(NAME Python.Module COMMAND ${RILIEVO_BPY_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 300
                       ENVIRONMENT "RILIEVO_MODULE_DIR=${PROJECT_BINARY_DIR}/addon/rilievo;RILIEVO_LARGE_ALLOCATIONS_FAIL=$<TARGET_FILE:rilievo_large_allocations_fail>")
endif()

# The docs stay true: every path the architecture page's picture names, and every relative link in
# README.md and docs/, exists. Plain Python, nothing built.
add_test(NAME Docs.ArchitectureAndLinks
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_architecture.py ${PROJECT_SOURCE_DIR})
set_tests_properties(Docs.ArchitectureAndLinks PROPERTIES TIMEOUT 60)
# The core's layers include only below themselves, in native/src/README.md's order.
add_test(NAME Docs.Layers COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(Docs.Layers PROPERTIES TIMEOUT 60)
