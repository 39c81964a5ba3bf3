#include "core/frontier.h"
