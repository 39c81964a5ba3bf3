#include "core/astar.h"
