#pragma once
// The one assertion of the fuzz targets: a broken contract prints what broke and aborts, which
// libFuzzer reports as a crash with the input that caused it. Unlike assert() it holds in every
// build type.

#include <cstdio>
#include <cstdlib>

#define VOREX_FUZZ_CHECK(condition, what)                                                 \
  do {                                                                                    \
    if (!(condition)) {                                                                   \
      std::fprintf(stderr, "%s:%d: contract broken: %s (%s)\n", __FILE__, __LINE__, what, \
                   #condition);                                                           \
      std::abort();                                                                       \
    }                                                                                     \
  } while (false)
