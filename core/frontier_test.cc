#include "core/frontier.h"

#include <gtest/gtest.h>
