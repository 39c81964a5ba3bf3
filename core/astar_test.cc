#include "core/astar.h"

#include <gtest/gtest.h>
