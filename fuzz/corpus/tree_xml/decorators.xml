<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Inverter><Condition ID="Busy"/></Inverter>
      <Fallback name="Pick">
        <Condition ID="Done" _failureIf="!Ready"/>
        <Action ID="Work" _successIf="Done &amp;&amp; (Ready || !Busy)"/>
      </Fallback>
      <SubTree ID="Tail" _autoremap="true"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Tail">
    <ReactiveSequence>
      <ForceSuccess><Action ID="Tidy"/></ForceSuccess>
      <AlwaysFailure/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
