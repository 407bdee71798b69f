#include <gtest/gtest.h>
#include "sim/world.h"
TEST(Smoke, Builds) { SUCCEED(); }
