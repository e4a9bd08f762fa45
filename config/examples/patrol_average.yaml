description: >-
  Average-criterion example: a robot patrols forever between its dock and a ward.
  From the dock it can go fast (one step, some collision risk) or carefully (gets
  away only half the time, otherwise stays one more step); from the ward it returns
  either through the ward (private) or around it (more energy).
criterion: average
initial: dock
qas:
  - {name: energy, kind: standard, unit: watt-hour, unit_plural: watt-hours, weight: 1.0}
  - {name: collisions, kind: count, event: collision, weight: 10.0}
  - name: intrusion
    kind: nonstandard
    noun: intrusiveness
    weight: 1.0
    levels: {public: 0, private: 3}
transitions:
  - {state: dock, action: fast, next: ward, qa: {energy: 2, collisions: 0.2}}
  - {state: dock, action: careful, next: {ward: 0.5, dock: 0.5}, qa: {energy: 1}}
  - {state: ward, action: through, next: dock, qa: {energy: 1, intrusion: {private: 1}}}
  - {state: ward, action: around, next: dock, qa: {energy: 3, intrusion: {public: 1}}}
