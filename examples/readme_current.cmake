# The README shows example 04 in full: fails when its code block is no longer the file's text.
file(READ ${SRC}/README.md readme)
file(READ ${SRC}/examples/04_pick_place_sim.cpp example)
string(FIND "${readme}" "```cpp\n${example}```" at)
if(at EQUAL -1)
  message(FATAL_ERROR "README.md does not show examples/04_pick_place_sim.cpp as it is: copy the "
                      "file into the code block under 'A pick-and-place job from your own code'")
endif()
