# libFuzzer harnesses for every parser that reads untrusted input (see docs/fuzzing.md).
