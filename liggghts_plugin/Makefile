# SPDX-License-Identifier: GPL-2.0-or-later
# wetshear: builds build/libliquidmigration.so against Debian's LIGGGHTS 3.8 (libliggghts-dev).
LIGGGHTS_INC ?= /usr/include/liggghts
CXX          ?= mpicxx
CXX          := mpicxx
CXXFLAGS     ?= -O3 -g0
BUILD        := build
GEN          := $(BUILD)/include
LIB          := $(BUILD)/libliquidmigration.so
SRCS         := cohesion_model_liquid_migration.cpp bridge_life_cycle.cpp wall_bridges.cpp liquid_exchange.cpp \
                liquid_parameters.cpp rupture_range.cpp dry_pair_compaction.cpp register_liquid_migration.cpp
HDRS         := $(wildcard *.h)
OBJS         := $(SRCS:%.cpp=$(BUILD)/%.o)

.PHONY: all clean
all: $(LIB)

$(GEN)/style_cohesion_model.h: gen_style_headers.sh
	sh gen_style_headers.sh $(LIGGGHTS_INC) $(GEN)

$(BUILD)/%.o: %.cpp $(HDRS) $(GEN)/style_cohesion_model.h Makefile
	$(CXX) $(CXXFLAGS) -std=c++11 -fPIC -Wall -Wno-unused-variable -Wno-unused-but-set-variable -Wno-maybe-uninitialized \
	  -isystem $(GEN) -isystem $(LIGGGHTS_INC) -c $< -o $@

$(LIB): $(OBJS)
	$(CXX) -shared -o $@ $(OBJS) -lliggghts

clean:
	rm -rf $(BUILD)
