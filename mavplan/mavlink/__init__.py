"""MAVLink for mavplan: talk to PX4 and ArduPilot vehicles, and simulate one.

- :mod:`.dialect` - the MAVLink 2 dialect and message helpers;
- :mod:`.transfer` - the ground-station side of the mission protocol (sans-I/O state machines);
- :mod:`.server` - the vehicle side of it, with PX4's and ArduPilot's rules (sans-I/O);
- :mod:`.storage` - what each autopilot keeps of an item; :mod:`.verify` compares with it;
- :mod:`.link` - a pymavlink connection, heartbeats, vehicle discovery, the I/O loop;
- :mod:`.signing` - MAVLink 2 signing keys;
- :mod:`.operations` - upload / download / clear / verify: the library API;
- :mod:`.results` - outcomes, messages and exit codes;
- :mod:`.sim` - the simulated vehicle (`mavplan sim`).

Import the submodules you need; this package imports nothing heavy by itself.
"""
