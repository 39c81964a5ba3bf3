#include "core/log_odds_map.h"

#include <gtest/gtest.h>
