# libFuzzer targets: mesh files into the readers, small random meshes and parameters into the
# pipeline. scripts/sanitize.sh runs each for a bounded time on a copy of corpus/.
foreach(target fuzz_mesh_readers fuzz_pipeline)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE rilievo_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
