#include "core/raycast.h"

#include <gtest/gtest.h>
