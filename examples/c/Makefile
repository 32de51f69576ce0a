# Builds the C API example against include/weirsph.h and the release cdylib.
#   cargo build --release && make -C examples/c run
#   make -C examples/c valgrind
# The program goes to target/c/ (OUT=...), linked with an rpath to LIBDIR.
ROOT    := $(abspath ../..)
TARGET  := $(if $(CARGO_TARGET_DIR),$(abspath $(CARGO_TARGET_DIR)),$(ROOT)/target)
LIBDIR  ?= $(TARGET)/release
OUT     ?= $(TARGET)/c
CC      ?= gcc
CFLAGS  ?= -O2 -g -Wall -Wextra -Wpedantic -std=c99
PROGRAM := $(OUT)/weirsph_example
ARGS    ?=

$(PROGRAM): weirsph_example.c $(ROOT)/include/weirsph.h $(LIBDIR)/libweirsph.so
	@mkdir -p $(OUT)
	$(CC) $(CFLAGS) -I$(ROOT)/include -o $@ $< -L$(LIBDIR) -lweirsph -lm -Wl,-rpath,$(LIBDIR)

build: $(PROGRAM)

run: $(PROGRAM)
	$(PROGRAM) $(ARGS)

valgrind: $(PROGRAM)
	valgrind --leak-check=full --num-callers=50 --error-exitcode=1 --suppressions=valgrind.supp $(PROGRAM) $(ARGS)

clean:
	rm -f $(PROGRAM)

.PHONY: build run valgrind clean
