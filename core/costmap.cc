#include "core/costmap.h"
