# fuzz/: libFuzzer targets for the parsers that take bytes from outside (configured only with
# VOREX_FUZZ, i.e. the `fuzz` preset; see the top-level CMakeLists.txt). Every source of the
# build is instrumented with -fsanitize=fuzzer-no-link,address,undefined and compiled at -O1 -g
# without NDEBUG, so asserts hold; the targets link core/ and proto/ only. `make fuzz` and
# `make test` run them with fuzz/run_fuzzers.sh; the seed corpus is fuzz/corpus/<target>/.

# vorex_add_fuzzer(NAME LIBS...): NAME.cc as a libFuzzer executable, part of `fuzz_targets`.
add_custom_target(fuzz_targets)
function(vorex_add_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets ${name})
endfunction()

vorex_add_fuzzer(framing_fuzzer vorex_wire)
vorex_add_fuzzer(convert_fuzzer vorex_wire)
vorex_add_fuzzer(map_load_fuzzer vorex_core opencv::core)
vorex_add_fuzzer(dds_convert_fuzzer vorex_dds)

# Writes the seed corpus from the wire samples and the Nav2 maps (see seed_corpus_main.cc).
add_executable(make_seed_corpus seed_corpus_main.cc)
target_link_libraries(make_seed_corpus PRIVATE vorex_dds vorex_core)
add_dependencies(fuzz_targets make_seed_corpus)
