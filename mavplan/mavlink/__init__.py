"""MAVLink for mavplan: talk to PX4 and ArduPilot vehicles, and simulate one.

- :mod:`.dialect` - the MAVLink 2 dialect and message helpers;
- :mod:`.transfer` - the ground-station side of the mission protocol (sans-I/O state machines),
  with :mod:`.timing`;
- :mod:`.server` - the vehicle side of it, with PX4's and ArduPilot's rules (sans-I/O);
- :mod:`.ftp`, :mod:`.ftp_client`, :mod:`.ftp_read` - MAVLink FTP (codec; sans-I/O writes,
  commands and burst reads); :mod:`.mission_files` - ArduPilot's ``@MISSION`` file format;
  :mod:`.ftp_missions` - lists over FTP; :mod:`.identify` - AUTOPILOT_VERSION;
- :mod:`.storage` - what each autopilot keeps of an item; :mod:`.verify` compares with it;
- :mod:`.link` - a pymavlink connection, heartbeats, vehicle discovery, the I/O loop
  (:mod:`.sockets` opens socket URLs, :mod:`.transport` moves the bytes);
- :mod:`.radio`, :mod:`.radio_relay` - a telemetry radio link, and a relay with one;
- :mod:`.signing` - MAVLink 2 signing keys;
- :mod:`.operations` - upload / download / clear / verify: the library API;
- :mod:`.results` - outcomes, messages and exit codes;
- :mod:`.sim` - the simulated vehicle (`mavplan sim`).

Import the submodules you need; this package imports nothing heavy by itself.
"""
