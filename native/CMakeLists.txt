# The core: a static library with no Python and no Blender in it.
add_library(rilievo_core STATIC
  src/active_set.cpp
  src/attach.cpp
  src/attachment_system.cpp
  src/back_handles.cpp
  src/cholmod_factor.cpp
  src/constraints.cpp
  src/depth_fit.cpp
  src/enhance.cpp
  src/errors.cpp
  src/factorization_cache.cpp
  src/frame.cpp
  src/hygiene.cpp
  src/handles_io.cpp
  src/lean_surface.cpp
  src/locate.cpp
  src/mesh.cpp
  src/mesh_checks.cpp
  src/mesh_io.cpp
  src/parameters.cpp
  src/params.cpp
  src/operators.cpp
  src/parts.cpp
  src/pipeline.cpp
  src/ply_checks.cpp
  src/png_image.cpp
  src/preview.cpp
  src/printable.cpp
  src/quality.cpp
  src/raster.cpp
  src/reference_solve.cpp
  src/resources.cpp
  src/report.cpp
  src/shapes.cpp
  src/solid_plate.cpp
  src/three_mf.cpp
  src/solver.cpp
  src/stage.cpp
  src/surface.cpp
  src/targets.cpp
  src/terrain.cpp
  src/topology.cpp
  src/undercuts.cpp
  src/voxel_grid.cpp
  src/weld.cpp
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
                      python/bind_io.cpp)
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
