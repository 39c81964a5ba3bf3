#include "core/map_io.h"
