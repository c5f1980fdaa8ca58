<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for an implab recording (`implab run --mcap` writes run.mcap):
     File > Load layout, then load the run.mcap (MCAP plugin, JSON messages).
     Curves are named /topic/field/subfield as PlotJuggler's JSON parser names them. -->
<root>
 <tabbed_widget parent="main_window" name="Main Window">
  <Tab tab_name="implab run" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.25;0.25;0.25;0.25" count="4">
     <DockArea name="normal force, N">
      <plot mode="TimeSeries" style="Lines">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/force/normal/normal_n" color="#1f77b4"/>
       <curve name="/force/normal/desired_n" color="#d62728"/>
      </plot>
     </DockArea>
     <DockArea name="F_int z, N: true and measured">
      <plot mode="TimeSeries" style="Lines">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/wrench/interaction/true/force/z" color="#2ca02c"/>
       <curve name="/wrench/interaction/measured/force/z" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="tool z, m: actual, desired, reference">
      <plot mode="TimeSeries" style="Lines">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/tool/state/position/z" color="#1f77b4"/>
       <curve name="/tool/reference/desired_position/z" color="#7f7f7f"/>
       <curve name="/tool/reference/reference_position/z" color="#9467bd"/>
      </plot>
     </DockArea>
     <DockArea name="joint torques, N·m">
      <plot mode="TimeSeries" style="Lines">
       <range left="0" right="1" top="1" bottom="0"/>
       <limitY/>
       <curve name="/joints/effort[0]" color="#1f77b4"/>
       <curve name="/joints/effort[1]" color="#ff7f0e"/>
       <curve name="/joints/effort[2]" color="#2ca02c"/>
       <curve name="/joints/effort[3]" color="#d62728"/>
       <curve name="/joints/effort[4]" color="#9467bd"/>
       <curve name="/joints/effort[5]" color="#8c564b"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="0"/>
 <Plugins>
  <plugin ID="DataLoad MCAP"/>
 </Plugins>
</root>
