# Two floors of an office joined by one lift, in the format of Open-RMF's navigation graphs.
# Written for Baton's tests. Level L1: a mail room behind `mail_door` (with a longer way round
# through the store), a corridor, the lift lobby and the lift cabin; level L2: the lift cabin,
# the lobby, a corridor and an office. Both lobbies are holding points (where hand-overs
# happen). Three robots: one homed on each floor and `lift_bot`, parked by the L1 lobby.
building_name: two_levels
lifts:
  LIFT_A: {position: [10.0, 0.0, 0.0], dims: [2.0, 2.0]}
levels:
  L1:
    vertices:
    - [0.0, 0.0, {name: mailroom_1}]
    - [5.0, 0.0, {name: ''}]
    - [8.0, 0.0, {name: lobby_1, is_holding_point: true}]
    - [10.0, 0.0, {name: lift_a_1, lift: LIFT_A}]
    - [5.0, -4.0, {name: charger_1, is_charger: true, is_parking_spot: true, spawn_robot_name: floor1_bot}]
    - [0.0, 6.0, {name: store_1, pickup_dispenser: parcel_dispenser}]
    - [5.0, 6.0, {name: ''}]
    - [8.0, -3.0, {name: park_1, is_parking_spot: true, spawn_robot_name: lift_bot}]
    lanes:
    - [0, 1, {door_name: mail_door}]
    - [1, 0, {door_name: mail_door}]
    - [1, 2, {}]
    - [2, 1, {}]
    - [2, 3, {}]
    - [3, 2, {}]
    - [1, 4, {}]
    - [4, 1, {}]
    - [0, 5, {}]
    - [5, 0, {}]
    - [5, 6, {}]
    - [6, 5, {}]
    - [6, 1, {}]
    - [1, 6, {}]
    - [2, 7, {}]
    - [7, 2, {}]
  L2:
    vertices:
    - [10.0, 0.0, {name: lift_a_2, lift: LIFT_A}]
    - [8.0, 0.0, {name: lobby_2, is_holding_point: true}]
    - [3.0, 0.0, {name: ''}]
    - [0.0, 0.0, {name: office_2, dropoff_ingestor: desk_ingestor}]
    - [3.0, -4.0, {name: charger_2, is_charger: true, is_parking_spot: true, spawn_robot_name: floor2_bot}]
    lanes:
    - [0, 1, {}]
    - [1, 0, {}]
    - [1, 2, {}]
    - [2, 1, {}]
    - [2, 3, {}]
    - [3, 2, {}]
    - [2, 4, {}]
    - [4, 2, {}]
