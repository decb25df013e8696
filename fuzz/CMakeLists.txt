# fuzz/: libFuzzer targets for the inputs a user or a damaged disk hands us: scene text, log
# files, checkpoint blobs. Built only with -DDEM_BUILD_FUZZ=ON and clang (scripts/fuzz does both);
# never part of the default build or of ctest.
foreach(name fuzz_scene fuzz_log_reader fuzz_checkpoint)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE dem_sim)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
