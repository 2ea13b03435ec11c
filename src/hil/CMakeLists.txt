# armkit::hil: the firmware in simavr wired to the simulated arm, and the protocol's host end in
# lockstep with it (hil_link). The only layer that sees simavr.
# Added by the root CMakeLists.txt when pkg-config finds simavr (PkgConfig::SIMAVR) and
# libsimavrparts (uart_pty) is found as a plain library: its .pc file requires GL for simavr's
# display parts, which this layer does not use.
find_package(Threads REQUIRED)
armkit_layer(hil
  SOURCES avr_hil.cpp hil_link.cpp
  PUBLIC armkit::sim armkit::drivers
  PRIVATE PkgConfig::SIMAVR ${ARMKIT_SIMAVRPARTS_LIBRARY} Threads::Threads util)
