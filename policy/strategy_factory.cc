#include "policy/strategy.h"
