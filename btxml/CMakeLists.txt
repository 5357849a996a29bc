# Reads BehaviorTree.CPP v4 XML into cbtrl::bt trees. tinyxml2 stays inside.
cbtrl_add_library(cbtrl_btxml
  SOURCES src/xml_loader.cpp
  PUBLIC_DEPS cbtrl::bt
  PRIVATE_DEPS tinyxml2::tinyxml2 cbtrl::io)
add_library(cbtrl::btxml ALIAS cbtrl_btxml)
