# The core: a static library with no Python and no Blender in it, in layers that include only
# below themselves (src/README.md; tests/docs/check_layers.py keeps it so).
# The slowest to compile first (OpenVDB's and CGAL's templates, a minute or more each under the
# sanitizers), so that a parallel build is not left waiting on one of them at its end.
add_library(rilievo_core STATIC
  src/print/undercuts.cpp
  src/stages/targets.cpp
  src/print/lean_surface.cpp
  src/base/errors.cpp
  src/base/handles_io.cpp
  src/base/parameters.cpp
  src/base/params.cpp
  src/base/resources.cpp
  src/base/stage.cpp
  src/base/threads.cpp
  src/mesh/hygiene.cpp
  src/mesh/intrinsic_laplacian.cpp
  src/mesh/mesh.cpp
  src/mesh/mesh_checks.cpp
  src/mesh/mesh_io.cpp
  src/mesh/operators.cpp
  src/mesh/ply_checks.cpp
  src/mesh/png_image.cpp
  src/mesh/raster.cpp
  src/mesh/shapes.cpp
  src/mesh/topology.cpp
  src/mesh/voxel_grid.cpp
  src/mesh/weld.cpp
  src/solve/cholmod_factor.cpp
  src/solve/factorization_cache.cpp
  src/solve/reference_solve.cpp
  src/solve/solver.cpp
  src/measure/preview.cpp
  src/measure/quality.cpp
  src/measure/report.cpp
  src/stages/active_set.cpp
  src/stages/ams.cpp
  src/stages/attach.cpp
  src/stages/attachment_system.cpp
  src/stages/back_handles.cpp
  src/stages/constraints.cpp
  src/stages/depth_fit.cpp
  src/stages/enhance.cpp
  src/stages/frame.cpp
  src/stages/locate.cpp
  src/stages/parts.cpp
  src/stages/pipeline.cpp
  src/stages/surface.cpp
  src/print/printable.cpp
  src/print/solid_plate.cpp
  src/print/terrain.cpp
  src/print/three_mf.cpp
)
target_include_directories(rilievo_core
  PUBLIC include
  PRIVATE src)
target_link_libraries(rilievo_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE OpenMeshCore CGAL::CGAL CGAL::TBB_support PNG::PNG OpenVDB::openvdb meshoptimizer::meshoptimizer rilievo_lib3mf rilievo_cholmod Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(rilievo_core PRIVATE _USE_MATH_DEFINES)
if(OpenMP_CXX_FOUND)
  target_link_libraries(rilievo_core PRIVATE OpenMP::OpenMP_CXX)
elseif(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(rilievo_core PRIVATE -Wno-unknown-pragmas)
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(rilievo_core PRIVATE -Wall -Wextra)
endif()

add_executable(rilievo cli/main.cpp)
target_link_libraries(rilievo PRIVATE rilievo_core CLI11::CLI11)
# The CLI sits at the top of the build tree, where the README and scripts look for it.
set_target_properties(rilievo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

if(RILIEVO_BUILD_PYTHON)
  # One thin binding file per area; the module lands inside the add-on package (see addon/), or
  # in the wheel's `rilievo` package.
  pybind11_add_module(_rilievo python/module.cpp python/convert.cpp python/bind_relief.cpp python/bind_printable.cpp
                      python/bind_io.cpp python/bind_operators.cpp)
  target_link_libraries(_rilievo PRIVATE rilievo_core)
endif()

if(RILIEVO_WHEEL)
  # The wheel (pyproject.toml): the module beside the package's Python files, the CLI inside the
  # package (`rilievo` on the PATH execs it: python/rilievo/_cli.py). auditwheel vendors what is
  # left dynamic and points both at it.
  install(TARGETS _rilievo LIBRARY DESTINATION rilievo)
  install(TARGETS rilievo RUNTIME DESTINATION rilievo/bin)
  return()
endif()

# Writes a generated sample mesh: how the demo and the benchmark get meshes without shipping any.
add_executable(rilievo_shapes cli/shapes_main.cpp)
target_link_libraries(rilievo_shapes PRIVATE rilievo_core CLI11::CLI11)
set_target_properties(rilievo_shapes PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The benchmark (scripts/bench.sh): sees the internal headers to time a bare factor + solve.
add_executable(rilievo_bench bench/bench_main.cpp)
target_include_directories(rilievo_bench PRIVATE src)
target_link_libraries(rilievo_bench PRIVATE rilievo_core CLI11::CLI11 rilievo_cholmod)
set_target_properties(rilievo_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
