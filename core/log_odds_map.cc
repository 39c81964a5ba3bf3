#include "core/log_odds_map.h"
