#include "core/coverage.h"

#include <gtest/gtest.h>
