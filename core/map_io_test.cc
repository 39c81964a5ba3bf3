#include "core/map_io.h"

#include <gtest/gtest.h>
