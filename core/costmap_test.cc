#include "core/costmap.h"

#include <gtest/gtest.h>
