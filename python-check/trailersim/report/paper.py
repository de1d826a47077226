"""The paper's printed numbers, transcribed as text (the digits it prints, so that "±1 in the
last printed digit" is known per cell).

Source: ``Design and Control of Vehicle Trailer with Onboard Power supply`` (the seed text).
The text extraction of its tables splits some numbers with a stray space ("120.58 3",
"11.51 3", "147.15 0"); they are joined here. Nothing else is edited.
"""

from __future__ import annotations

# Table 5 (General Parameter Details) — the inputs of Tables 2 and 4
WEIGHT_UNLOADED = 9810.0     # N  (1000 kg · 9.81)
WEIGHT_LOADED = 14715.0      # N  (1500 kg · 9.81)
MASS_UNLOADED = 1000.0       # kg (Table 1)
MASS_LOADED = 1500.0         # kg (Table 1)
FRONTAL_AREA = 1.0           # m²
RHO = 1.2                    # kg/m³
CD = 0.3
K_O = 0.01                   # rolling-resistance coefficient
MPH = 0.44704                # m/s per mph (exact, international mile)

# Table 2 columns: V (mph), V (m/s), RR, WR, RL (N; Table 3 says "(W)"), RLP (kW), RLP (hp)
TABLE2_COLUMNS = ("v_mph", "v_ms", "RR", "WR", "RL", "RLP_kW", "RLP_hp")
TABLE2 = {
    "unloaded": [
        ("0.000", "0.000", "98.10", "0.000", "98.100", "0.000", "0.000"),
        ("25.000", "11.176", "98.10", "22.483", "120.583", "1.348", "1.807"),
        ("35.000", "15.646", "98.10", "44.066", "142.166", "2.224", "2.983"),
        ("45.000", "20.117", "98.10", "72.843", "170.943", "3.439", "4.611"),
        ("55.000", "24.587", "98.10", "108.81", "206.91", "5.087", "6.822"),
        ("60.000", "26.822", "98.10", "129.49", "227.59", "6.105", "8.187"),
        ("70.000", "31.293", "98.10", "176.26", "274.36", "8.586", "11.513"),
        ("75.000", "33.528", "98.10", "202.34", "300.44", "10.073", "13.508"),
        ("80.000", "35.763", "98.10", "230.22", "328.32", "11.742", "15.746"),
    ],
    "loaded": [
        ("0.000", "0.000", "147.150", "0.000", "147.150", "0.000", "0.000"),
        ("25.000", "11.176", "147.150", "22.483", "169.633", "1.896", "2.542"),
        ("35.000", "15.646", "147.150", "44.066", "191.216", "2.992", "4.012"),
        ("45.000", "20.117", "147.150", "72.843", "219.993", "4.426", "5.935"),
        ("55.000", "24.587", "147.150", "108.815", "255.965", "6.293", "8.440"),
        ("60.000", "26.822", "147.150", "129.499", "276.649", "7.420", "9.951"),
        ("70.000", "31.293", "147.150", "176.263", "323.413", "10.121", "13.572"),
        ("75.000", "33.528", "147.150", "202.343", "349.493", "11.718", "15.714"),
        ("80.000", "35.763", "147.150", "230.221", "377.371", "13.496", "18.098"),
    ],
}

# The worked example above Table 4: "Power = m·v²/(2t) = 1500·(96.5606·(5/18)²)/(2·7.4)
# = 53958.04093 W = 72.35892482 hp"; unloaded "35972.02729 W".
WORKED_V_KMH = 96.5606
WORKED_T_PRINTED = 7.4       # the denominator as printed (2·7.4)
WORKED_LOADED_W = "53958.04093"
WORKED_LOADED_HP = "72.35892482"
WORKED_UNLOADED_W = "35972.02729"

# Table 4 columns: acceleration (m/s²), speed (m/s), 0–60 mph time (s), loaded (hp), unloaded (hp)
TABLE4_COLUMNS = ("a", "v", "t", "loaded_hp", "unloaded_hp")
TABLE4 = [
    ("2.68", "26.82", "10.00", "72.36", "48.24"),
    ("0.50", "26.82", "53.64", "13.49", "9.00"),
    ("1.00", "26.82", "26.82", "26.98", "18.00"),
    ("1.50", "26.82", "17.88", "40.47", "27.00"),
    ("2.00", "26.82", "13.41", "53.95", "36.00"),
    ("2.50", "26.82", "10.73", "67.44", "45.00"),
]
DRIVE_RATING_HP = 75.0       # "DC Motor Requirements = 75 hp"
