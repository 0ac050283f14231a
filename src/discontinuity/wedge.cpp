#include "discontinuity/critical.h"
