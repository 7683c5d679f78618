"""Generate miniwob_html/data/airports.js for the book-flight-form task.

Usage: python tools/make_airports.py [--out PATH]

Reads the airport facts of the PyPI package `airportsdata` (MIT licence; install
it by hand, it is not a project dependency) and country names from the IANA tz
database's iso3166.tab (public domain; shipped by the `tzdata` package and in
/usr/share/zoneinfo). Writes `window.QWEB_AIRPORTS = [[code, city, region], ...]`:
one airport per city (so a city name alone picks one airport; a major hub, else
an international airport, else one of a multi-airport metro area), keeping the
cities whose chosen airport is one of those (airports with real ICAO and IATA codes). `region`
is the US state's postal code for US airports, else the country's name.
Prints the instruction vocabulary of the task (see `vocabulary`).
"""

from __future__ import annotations

import argparse
import csv
import importlib.resources
import json
import re
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "miniwob_html" / "data" / "airports.js"
TASK_JSON = ROOT / "miniwob_html" / "tasks" / "book-flight-form.json"

# Date tokens of the task's instructions: MM/DD/YYYY within one 31-day month.
MONTH, YEAR, DAYS = 1, 2026, 31
TEMPLATE_WORDS = "book the flight from to on".split()

# Large passenger airports, listed first-preferred for cities with several.
HUBS = """
ATL LAX ORD DFW DEN JFK SFO SEA LAS MCO EWR CLT PHX IAH MIA BOS MSP FLL DTW PHL
BWI SLC SAN IAD TPA PDX HNL AUS BNA STL MSY RDU SJC OAK SMF SAT MCI CLE IND PIT
CMH CVG ANC ABQ BUF MKE JAX OMA RIC SNA BDL ONT
YYZ YVR YUL YYC YEG YOW YWG YHZ MEX CUN GDL MTY TIJ SJD PVR HAV SJU NAS MBJ PUJ
LHR CDG AMS FRA IST MAD BCN MUC FCO DUB ZRH CPH OSL ARN VIE BRU LIS MXP ATH HEL
PRG WAW BUD MAN EDI GVA HAM DUS BER NCE LYS OPO AGP PMI SVO LED KBP OTP SOF BEG
ZAG KEF RIX VNO TLL BHX GLA STR CGN VCE NAP BLQ
HND KIX PEK PVG CAN SZX CTU HKG TPE ICN SIN BKK KUL CGK MNL DEL BOM BLR MAA HYD
CCU DXB DOH AUH RUH JED TLV SGN HAN DAC KHI LHE ISB CMB KTM MLE AMM BAH KWI MCT
CTS NGO FUK OKA XIY KMG CKG HGH WUH NKG XMN DPS CEB KTI RGN TAS ALA
SYD MEL BNE PER AKL ADL CHC WLG OOL CNS NAN PPT
JNB CPT CAI ADD NBO LOS CMN ALG TUN ACC DAR DSS ABV KRT EBB
GRU GIG BOG LIM SCL EZE BSB PTY UIO CCS MVD SJO SAL GUA
""".split()

US_STATES = {
    "Alabama": "AL",
    "Alaska": "AK",
    "Arizona": "AZ",
    "Arkansas": "AR",
    "California": "CA",
    "Colorado": "CO",
    "Connecticut": "CT",
    "Delaware": "DE",
    "District of Columbia": "DC",
    "Florida": "FL",
    "Georgia": "GA",
    "Hawaii": "HI",
    "Idaho": "ID",
    "Illinois": "IL",
    "Indiana": "IN",
    "Iowa": "IA",
    "Kansas": "KS",
    "Kentucky": "KY",
    "Louisiana": "LA",
    "Maine": "ME",
    "Maryland": "MD",
    "Massachusetts": "MA",
    "Michigan": "MI",
    "Minnesota": "MN",
    "Mississippi": "MS",
    "Missouri": "MO",
    "Montana": "MT",
    "Nebraska": "NE",
    "Nevada": "NV",
    "New Hampshire": "NH",
    "New Jersey": "NJ",
    "New Mexico": "NM",
    "New York": "NY",
    "North Carolina": "NC",
    "North Dakota": "ND",
    "Ohio": "OH",
    "Oklahoma": "OK",
    "Oregon": "OR",
    "Pennsylvania": "PA",
    "Rhode Island": "RI",
    "South Carolina": "SC",
    "South Dakota": "SD",
    "Tennessee": "TN",
    "Texas": "TX",
    "Utah": "UT",
    "Vermont": "VT",
    "Virginia": "VA",
    "Washington": "WA",
    "West Virginia": "WV",
    "Wisconsin": "WI",
    "Wyoming": "WY",
    "Puerto Rico": "PR",
    "Virgin Islands": "VI",
}

# City fields of the data that are not what a traveller would type.
# (Mostly hubs whose city field names the suburb the airport stands in.)
CITY_FIX = {
    "YVR": "Vancouver",
    "YYZ": "Toronto",
    "YUL": "Montreal",
    "IST": "Istanbul",
    "BEG": "Belgrade",
    "DUG": "Douglas",
    "EZE": "Buenos Aires",
    "CTS": "Sapporo",
    "NGO": "Nagoya",
    "PTY": "Panama City",
    "CVG": "Cincinnati",
    "BDL": "Hartford",
    "GSP": "Greenville",
    "FRA": "Frankfurt",
    "NAP": "Naples",
    "VCE": "Venice",
    "MDE": "Medellin",
    "MFM": "Macau",
    "KTI": "Phnom Penh",
    "DSS": "Dakar",
    "DPS": "Denpasar",
    "DJJ": "Jayapura",
    "MFE": "McAllen",
    "GOX": "Goa",
    "CFU": "Corfu",
}

# iso3166.tab names that read oddly in a flight form.
COUNTRY_FIX = {
    "GB": "United Kingdom",
    "US": "United States",
    "KR": "South Korea",
    "KP": "North Korea",
    "CD": "DR Congo",
    "CG": "Congo",
    "MM": "Myanmar",
    "SZ": "Eswatini",
    "AS": "American Samoa",
    "WS": "Samoa",
    "VG": "British Virgin Islands",
    "VI": "US Virgin Islands",
    "TC": "Turks and Caicos Islands",
    "CC": "Cocos Islands",
    "MF": "Saint Martin",
    "SX": "Sint Maarten",
    "KN": "Saint Kitts and Nevis",
    "PM": "Saint Pierre and Miquelon",
    "LC": "Saint Lucia",
    "VC": "Saint Vincent",
    "BL": "Saint Barthelemy",
    "SH": "Saint Helena",
    "BQ": "Caribbean Netherlands",
    "CF": "Central African Republic",
}

BAD_NAME = re.compile(
    r"heliport|seaplane|sea plane|air base|air force|airstrip|army|naval|"
    r"military|ranch|strip|mine|hospital|station|airpark|air park|lodge|camp",
    re.I,
)
LOWER_PARTICLES = {"de", "da", "do", "dos", "das", "del", "la"}
SPECIAL = str.maketrans(
    {
        "ð": "d",
        "Ð": "D",
        "þ": "th",
        "Þ": "Th",
        "ø": "o",
        "Ø": "O",
        "ł": "l",
        "Ł": "L",
        "æ": "ae",
        "Æ": "Ae",
        "ß": "ss",
        "đ": "d",
        "Đ": "D",
        "ı": "i",
        "’": "'",
        "`": "'",
    }
)


def ascii_fold(s: str) -> str:
    """Drop accents (Sao Paulo, Reykjavik) so every label is plain ASCII."""
    s = unicodedata.normalize("NFKD", s.translate(SPECIAL))
    return "".join(ch for ch in s if not unicodedata.combining(ch))


def clean_city(city: str) -> str | None:
    """The city as a user would type it, or None when it does not look like a city name."""
    city = ascii_fold(city).split("/")[0].split("(")[0].strip(" -,")
    city = re.sub(r"\s+", " ", city)
    if not re.fullmatch(r"[A-Za-z][A-Za-z .'-]*[A-Za-z.]", city) or len(city) < 3:
        return None
    words = city.split(" ")
    words = [w.lower() if i and w.lower() in LOWER_PARTICLES else w for i, w in enumerate(words)]
    return " ".join(words)


def country_names() -> dict[str, str]:
    """ISO 3166 code -> country name, from the tz database."""
    try:
        text = importlib.resources.files("tzdata").joinpath("zoneinfo/iso3166.tab").read_text("utf-8")
    except (ModuleNotFoundError, FileNotFoundError):
        text = Path("/usr/share/zoneinfo/iso3166.tab").read_text("utf-8")
    names = {}
    for line in text.splitlines():
        if line and not line.startswith("#"):
            code, name = line.split("\t")[:2]
            names[code] = name.replace(" & ", " and ").replace("St ", "Saint ")
    names.update(COUNTRY_FIX)
    return names


def metro_cities() -> set[str]:
    """Cities with several airports under one IATA city code (big metro areas)."""
    path = importlib.resources.files("airportsdata").joinpath("iata_macs.csv")
    with path.open(encoding="utf-8") as f:
        return {row["Airport Code"] for row in csv.DictReader(f)}


def score(a: dict, metro: set[str]) -> tuple:
    """Sort key: smaller is preferred."""
    code, name = a["iata"], a["name"]
    hub = HUBS.index(code) if code in HUBS else len(HUBS)
    intl = bool(re.search(r"international|intl", name, re.I))
    return (hub, not intl, code not in metro, bool(BAD_NAME.search(name)), code)


def select() -> list[list[str]]:
    """Every hub, international or metro-area airport, one per city, sorted by city."""
    import airportsdata  # noqa: PLC0415 (only the generator needs it)

    countries = country_names()
    metro = metro_cities()
    best: dict[str, tuple] = {}
    for a in airportsdata.load("IATA").values():
        code, country = a["iata"], a["country"]
        if not re.fullmatch(r"[A-Z]{3}", code) or not re.fullmatch(r"[A-Z]{4}", a["icao"] or ""):
            continue
        city = clean_city(CITY_FIX.get(code, a["city"] or ""))
        if city is None:
            continue
        if country == "US":
            region = US_STATES.get(a["subd"])
        else:
            region = ascii_fold(countries.get(country, ""))
        if not region:
            continue
        key = score(a, metro)
        if key[3] and key[0] == len(HUBS):
            continue  # heliports, air bases, strips
        if city.lower() not in best or key < best[city.lower()][0]:
            best[city.lower()] = (key, [code, city, region])
    # The city's best airport must be a hub, international, or in a metro area.
    chosen = [row for key, row in best.values() if key[0] < len(HUBS) or not key[1] or not key[2]]
    missing = sorted(set(HUBS) - {row[0] for row in chosen})
    if missing:
        print("hubs not chosen (another airport of the city won, or filtered):", " ".join(missing))
    return sorted(chosen, key=lambda r: (r[1].lower(), r[0]))


def vocabulary(rows: list[list[str]]) -> dict[str, int]:
    """Distinct lower-case words of the task's instructions and menu labels."""
    tok = re.compile(r"[a-z0-9]+")
    dates = [f"{MONTH:02d}/{d:02d}/{YEAR}" for d in range(1, DAYS + 1)]
    date_words = {w for d in dates for w in tok.findall(d)}
    city_words = {w for r in rows for w in tok.findall(r[1].lower())}
    region_words = {w for r in rows for w in tok.findall(r[2].lower())}
    code_words = {r[0].lower() for r in rows}
    instr = city_words | date_words | set(TEMPLATE_WORDS)
    total = instr | region_words | code_words
    return {
        "instruction": len(instr),
        "total": len(total),
        "cities": len(city_words),
        "regions": len(region_words),
        "codes": len(code_words),
        "dates": len(date_words),
    }


def main() -> None:
    """Write airports.js and print the counts."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args()
    rows = select()
    labels = [f"{c}, {r} ({k})" for k, c, r in rows]
    assert len(set(labels)) == len(rows) and len({r[1].lower() for r in rows}) == len(rows)
    vocab = vocabulary(rows)
    n = len(rows)
    space = n * (n - 1) * DAYS
    body = ",\n".join(json.dumps(r) for r in rows)
    Path(args.out).write_text(
        "// Generated by tools/make_airports.py; do not edit by hand.\n"
        "// Airport facts from the airportsdata package (https://github.com/mborsetti/airportsdata),\n"
        "// MIT licence, Copyright (c) 2020- Mike Borsetti, including data from mwgg/Airports (MIT).\n"
        "// Country names from the IANA tz database iso3166.tab (public domain).\n"
        f"// {n} airports, one per city: [IATA code, city, US state or country], sorted by city.\n"
        f"window.QWEB_AIRPORTS = [\n{body}\n];\n",
        encoding="utf-8",
    )
    print(f"wrote {args.out}: {n} airports, {len({r[2] for r in rows})} regions")
    print(f"instruction space {n}*{n - 1}*{DAYS} = {space}")
    print("vocabulary", json.dumps(vocab))
    if TASK_JSON.exists():
        meta = json.loads(TASK_JSON.read_text(encoding="utf-8"))
        if meta.get("instruction_space") != space or meta.get("vocabulary") != vocab["total"]:
            print(
                f"note: {TASK_JSON.name} says instruction_space={meta.get('instruction_space')}, "
                f"vocabulary={meta.get('vocabulary')}"
            )


if __name__ == "__main__":
    main()
