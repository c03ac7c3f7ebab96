# mk/install.mk: `make install` puts hypoload where a user's shell and man find it.
#
#   make install [PREFIX=/usr/local] [DESTDIR=] [BIN=build/rel/hypoload]
#
# PREFIX/bin/hypoload, the stdlib in PREFIX/share/hypoload/stdlib (the binary finds it there,
# relative to itself: app/cli_stdlib.c), the editor files in PREFIX/share/hypoload/editors and
# hypoload.1 in PREFIX/share/man/man1. BIN picks the binary to install (default the release
# build, built if missing; the tests install the ASan one). DESTDIR is prepended to every path
# (staged installs for packaging). PREFIX is also compiled into the binary as its last place to
# look, at its first build: a later install to another prefix does not rebuild it.

PREFIX  ?= /usr/local
DESTDIR ?=
BIN     ?= $(B)/rel/hypoload

$(B)/rel/app/cli_stdlib.o $(B)/asan/app/cli_stdlib.o: CPPFLAGS += -DHYPOLOAD_PREFIX='"$(PREFIX)"'

INSTALL_ROOT := $(DESTDIR)$(PREFIX)

.PHONY: install uninstall
install: $(BIN)
	install -d $(INSTALL_ROOT)/bin $(INSTALL_ROOT)/share/hypoload $(INSTALL_ROOT)/share/man/man1
	install -m 755 $(BIN) $(INSTALL_ROOT)/bin/hypoload
	rm -rf $(INSTALL_ROOT)/share/hypoload/stdlib $(INSTALL_ROOT)/share/hypoload/editors
	cp -R stdlib $(INSTALL_ROOT)/share/hypoload/stdlib
	cp -R docs/editors $(INSTALL_ROOT)/share/hypoload/editors
	install -m 644 docs/hypoload.1 $(INSTALL_ROOT)/share/man/man1/hypoload.1

uninstall:
	rm -f $(INSTALL_ROOT)/bin/hypoload $(INSTALL_ROOT)/share/man/man1/hypoload.1
	rm -rf $(INSTALL_ROOT)/share/hypoload
