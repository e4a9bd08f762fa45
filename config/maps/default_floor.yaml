# Our own embedded building floor (not the original study's maps): a 40 m x 20 m office floor.
# A main hallway (h1..h7) runs west-east; north (n1..n3) and south (s1..s3) corridors run
# parallel to it. Offices are private, meeting rooms, the lab, the kitchen and the open desks
# semi-private; hallways, the lobby, the cafe and the lounge public. Some rooms are shortcuts
# between corridors: quicker, but intrusive. Coordinates are metres; a corridor's length is the
# distance between its ends unless it says otherwise (the lobby-elevator ramp is longer).
name: default_floor
scale: 1.0
locations:
  - {id: lobby,       x: 0.0,  y: 10.0, area: public}
  - {id: reception,   x: 2.0,  y: 5.0,  area: public}
  - {id: elevator,    x: 2.0,  y: 15.0, area: public}
  - {id: h1,          x: 5.0,  y: 10.0, area: public}
  - {id: h2,          x: 10.0, y: 10.0, area: public}
  - {id: h3,          x: 15.0, y: 10.0, area: public}
  - {id: h4,          x: 20.0, y: 10.0, area: public}
  - {id: h5,          x: 25.0, y: 10.0, area: public}
  - {id: h6,          x: 30.0, y: 10.0, area: public}
  - {id: h7,          x: 35.0, y: 10.0, area: public}
  - {id: east_stairs, x: 40.0, y: 10.0, area: public}
  - {id: n1,          x: 10.0, y: 16.0, area: public}
  - {id: n2,          x: 20.0, y: 16.0, area: public}
  - {id: n3,          x: 30.0, y: 16.0, area: public}
  - {id: s1,          x: 10.0, y: 4.0,  area: public}
  - {id: s2,          x: 20.0, y: 4.0,  area: public}
  - {id: s3,          x: 30.0, y: 4.0,  area: public}
  - {id: cafe,        x: 15.0, y: 18.0, area: public}
  - {id: lounge,      x: 30.0, y: 13.0, area: public}
  - {id: kitchen,     x: 25.0, y: 18.0, area: semi-private}
  - {id: meeting_a,   x: 5.0,  y: 16.0, area: semi-private}
  - {id: meeting_b,   x: 35.0, y: 16.0, area: semi-private}
  - {id: lab,         x: 25.0, y: 1.0,  area: semi-private}
  - {id: copy_room,   x: 15.0, y: 4.0,  area: semi-private}
  - {id: open_desks,  x: 20.0, y: 13.0, area: semi-private}
  - {id: office_1,    x: 6.0,  y: 2.0,  area: private}
  - {id: office_2,    x: 14.0, y: 1.0,  area: private}
  - {id: office_3,    x: 34.0, y: 2.0,  area: private}
  - {id: office_4,    x: 38.0, y: 6.0,  area: private}
  - {id: office_5,    x: 12.0, y: 19.0, area: private}
  - {id: office_6,    x: 32.0, y: 19.0, area: private}
  - {id: server_room, x: 40.0, y: 2.0,  area: private}
corridors:
  # main hallway
  - {from: lobby, to: h1}
  - {from: h1, to: h2, density: sparse}
  - {from: h2, to: h3}
  - {from: h3, to: h4, density: dense}
  - {from: h4, to: h5}
  - {from: h5, to: h6, density: sparse}
  - {from: h6, to: h7}
  - {from: h7, to: east_stairs, density: dense}
  # west end
  - {from: lobby, to: elevator, length: 6.5}
  - {from: lobby, to: reception}
  - {from: elevator, to: meeting_a}
  - {from: meeting_a, to: n1}
  - {from: meeting_a, to: h1, density: sparse}
  - {from: reception, to: office_1}
  - {from: office_1, to: s1}
  - {from: reception, to: h1}
  # north corridor
  - {from: n1, to: h2}
  - {from: n1, to: n2, density: sparse}
  - {from: n2, to: n3}
  - {from: n1, to: office_5}
  - {from: office_5, to: cafe}
  - {from: n1, to: cafe, density: dense}
  - {from: cafe, to: n2, density: dense}
  - {from: n2, to: kitchen}
  - {from: kitchen, to: n3, density: sparse}
  - {from: n2, to: open_desks}
  - {from: open_desks, to: h4}
  - {from: n3, to: lounge}
  - {from: lounge, to: h6, density: sparse}
  - {from: n3, to: office_6}
  - {from: office_6, to: meeting_b}
  - {from: n3, to: meeting_b, density: dense}
  - {from: meeting_b, to: h7}
  # south corridor
  - {from: s1, to: h2}
  - {from: s1, to: copy_room}
  - {from: copy_room, to: s2, density: sparse}
  - {from: s1, to: office_2}
  - {from: office_2, to: copy_room}
  - {from: s2, to: h4, density: sparse}
  - {from: s2, to: s3, density: dense}
  - {from: s2, to: lab}
  - {from: lab, to: s3}
  - {from: s3, to: h6}
  - {from: s3, to: office_3}
  - {from: office_3, to: server_room}
  - {from: office_3, to: office_4}
  - {from: office_4, to: h7}
  - {from: office_4, to: east_stairs}
  - {from: server_room, to: east_stairs, density: sparse}
