# libFuzzer targets (docs/faults.md): configure with CXX=clang++ CC=clang -DQS_FUZZ=ON; run with
# tests/fuzz/run.sh (bounded time per target, seed corpora from the examples and a real run).
foreach(t scene sweep state png lammps dump h5md)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE qs_app qs_render qs_sim)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
