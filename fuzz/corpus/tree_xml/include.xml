<root BTCPP_format="4">
  <include path="other.xml"/>
  <BehaviorTree ID="Main"><Action ID="A"/></BehaviorTree>
</root>
