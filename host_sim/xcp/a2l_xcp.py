"""The A2L's XCP part: the IF_DATA XCP blocks that say what the slave does, and the A2ML that
types them (the XCP 1.x IF_DATA structure for XCP on CAN).

Every figure here is what firmware/comm/xcp.c answers, and tests/py/test_a2l_tools.py asks
the firmware for it and compares: CONNECT (CAL/PAG and DAQ, Intel byte order, byte
granularity, MAX_CTO = MAX_DTO = 8, protocol and transport layer version 1),
GET_DAQ_PROCESSOR_INFO (dynamic, prescaler, timestamps; 4 lists, 1 event, MIN_DAQ 0,
absolute ODT numbers, any address extension), GET_DAQ_RESOLUTION_INFO (byte granularity,
7 bytes an ODT entry, no STIM, a 4-byte timestamp in 1 us per list, not fixed), the
commands it implements, and one segment of two pages (0 the reference, read-only, 1 the
working page).
"""
from __future__ import annotations

# XCP's TIME_UNIT codes (EVENT, GET_DAQ_EVENT_INFO) and their length in nanoseconds
TIME_UNITS: tuple[tuple[str, int, int], ...] = (
    ("UNIT_1NS", 0, 1), ("UNIT_10NS", 1, 10), ("UNIT_100NS", 2, 100),
    ("UNIT_1US", 3, 1_000), ("UNIT_10US", 4, 10_000), ("UNIT_100US", 5, 100_000),
    ("UNIT_1MS", 6, 1_000_000), ("UNIT_10MS", 7, 10_000_000),
    ("UNIT_100MS", 8, 100_000_000), ("UNIT_1S", 9, 1_000_000_000),
)

# The commands the slave implements beyond the four every slave has (CONNECT, DISCONNECT,
# GET_STATUS, SYNCH), with their codes: anything else is ERR_CMD_UNKNOWN (xcp.c).
OPTIONAL_CMDS: tuple[tuple[str, int], ...] = (
    ("GET_COMM_MODE_INFO", 0xFB), ("GET_ID", 0xFA), ("GET_SEED", 0xF8), ("UNLOCK", 0xF7),
    ("SET_MTA", 0xF6), ("UPLOAD", 0xF5), ("SHORT_UPLOAD", 0xF4), ("DOWNLOAD", 0xF0),
    ("SET_CAL_PAGE", 0xEB), ("GET_CAL_PAGE", 0xEA), ("SET_DAQ_PTR", 0xE2),
    ("WRITE_DAQ", 0xE1), ("SET_DAQ_LIST_MODE", 0xE0), ("START_STOP_DAQ_LIST", 0xDE),
    ("START_STOP_SYNCH", 0xDD), ("GET_DAQ_CLOCK", 0xDC), ("GET_DAQ_PROCESSOR_INFO", 0xDA),
    ("GET_DAQ_RESOLUTION_INFO", 0xD9), ("FREE_DAQ", 0xD6), ("ALLOC_DAQ", 0xD5),
    ("ALLOC_ODT", 0xD4), ("ALLOC_ODT_ENTRY", 0xD3),
)
BASIC_CMDS = (("CONNECT", 0xFF), ("DISCONNECT", 0xFE), ("GET_STATUS", 0xFD), ("SYNCH", 0xFC))

# The slave's DAQ resources (xcp.h): lists, events, the largest ODT entry (a CAN frame's 8
# bytes less the packet id), the timestamp (4 bytes of 1 us, per list)
MAX_DAQ, MAX_EVENTS, MIN_DAQ, MAX_ODT_ENTRY_SIZE = 4, 1, 0, 7
TIMESTAMP_TICKS, TIMESTAMP_SIZE, TIMESTAMP_UNIT = 1, "SIZE_DWORD", "UNIT_1US"
SEED_KEY_DLL = "rbfctl_seedkey.dll"   # the seed & key library CANape and INCA load


def event_cycle(period_s: float) -> tuple[int, int]:
    """An event's period as XCP's (TIME_CYCLE, TIME_UNIT), both uchar: the cycle 1..255, the
    unit's code (3: 1 us, 6: 1 ms, TIME_UNITS). The coarsest unit that holds the period
    exactly (1 ms -> (1, 6), 40 ms -> (4, 7): 4 x 10 ms, 0.5 s -> (5, 8): 5 x 100 ms); a
    period no unit holds exactly, the finest unit whose count fits (333.3 us -> (33, 4):
    330 us). The period is taken to the nanosecond, which also removes a float32's noise
    (0.0010000000475 s is 1 ms)."""
    ns = round(period_s * 1e9)
    if not 1 <= ns <= 255 * 10**9:
        raise ValueError(f"an event period of {period_s!r} s is outside 1 ns .. 255 s")
    for _name, code, unit in reversed(TIME_UNITS):
        if ns % unit == 0 and ns // unit <= 255:
            return ns // unit, code
    for _name, code, unit in TIME_UNITS:  # inexact: as fine as a uchar allows
        if round(ns / unit) <= 255:
            return round(ns / unit), code
    raise AssertionError("unreachable: 1 s units hold up to 255 s")


def event_period_s(cycle: int, unit: int) -> float:
    """The period in seconds of an EVENT's (TIME_CYCLE, TIME_UNIT code)."""
    return cycle * {code: ns for _n, code, ns in TIME_UNITS}[unit] * 1e-9


def quote(text: str) -> str:
    """An A2L string literal: in double quotes, with backslash and quote escaped."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def if_data(can_id_cmd: int, can_id_res: int, bitrate: int, period_s: float,
            seed_key_dll: str = SEED_KEY_DLL) -> list[str]:
    """The MODULE's IF_DATA XCP: the protocol layer, the DAQ processor and its event, the
    calibration pages' processor, XCP on CAN."""
    cycle, unit = event_cycle(period_s)
    return [
        "    /begin IF_DATA XCP",
        # version 1.0, T1 = T2 = 1 s, T3..T7 unused (no programming, no resume)
        "      /begin PROTOCOL_LAYER 0x0100 1000 1000 0 0 0 0 0 8 8 BYTE_ORDER_MSB_LAST "
        "ADDRESS_GRANULARITY_BYTE",
        *[f"        OPTIONAL_CMD {name}" for name, _code in OPTIONAL_CMDS],
        f"        SEED_AND_KEY_EXTERNAL_FUNCTION {quote(seed_key_dll)}",
        "      /end PROTOCOL_LAYER",
        f"      /begin DAQ DYNAMIC {MAX_DAQ} {MAX_EVENTS} {MIN_DAQ} OPTIMISATION_TYPE_DEFAULT "
        "ADDRESS_EXTENSION_FREE IDENTIFICATION_FIELD_TYPE_ABSOLUTE "
        f"GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE {MAX_ODT_ENTRY_SIZE} NO_OVERLOAD_INDICATION",
        "        PRESCALER_SUPPORTED",
        f"        /begin TIMESTAMP_SUPPORTED {TIMESTAMP_TICKS} {TIMESTAMP_SIZE} {TIMESTAMP_UNIT}",
        "        /end TIMESTAMP_SUPPORTED",
        # name, short name, number 0, DAQ only, all lists, the period, priority 0
        f'        /begin EVENT "control period" "ctl" 0 DAQ {MAX_DAQ} {cycle} {unit} 0',
        "        /end EVENT",
        "      /end DAQ",
        "      /begin PAG 1",
        "      /end PAG",
        "      /begin XCP_ON_CAN 0x0100",
        f"        CAN_ID_MASTER 0x{can_id_cmd:X}",
        f"        CAN_ID_SLAVE 0x{can_id_res:X}",
        f"        BAUDRATE {bitrate}",
        "      /end XCP_ON_CAN",
        "    /end IF_DATA",
    ]


def segment_if_data() -> list[str]:
    """The calibration segment's IF_DATA XCP: segment 0, two pages, no address extension,
    compression or encryption; page 0 the reference (the configuration, read-only), page 1
    the working page (written by DOWNLOAD, initialised from segment 0's reference). The
    controller may run on either page (SET_CAL_PAGE), and XCP reads either."""
    return [
        "      /begin IF_DATA XCP",
        "        /begin SEGMENT 0 2 0 0 0",
        "          /begin PAGE 0 ECU_ACCESS_DONT_CARE XCP_READ_ACCESS_DONT_CARE "
        "XCP_WRITE_ACCESS_NOT_ALLOWED",
        "          /end PAGE",
        "          /begin PAGE 1 ECU_ACCESS_DONT_CARE XCP_READ_ACCESS_DONT_CARE "
        "XCP_WRITE_ACCESS_DONT_CARE",
        "            INIT_SEGMENT 0",
        "          /end PAGE",
        "        /end SEGMENT",
        "      /end IF_DATA",
    ]


def a2ml() -> list[str]:
    """The A2ML block: the types of IF_DATA XCP, from the XCP 1.x structure (common
    parameters, XCP on CAN), so that a tool parses the IF_DATA by the file's own
    definition."""
    return ["    /begin A2ML", *("      " + line if line else "" for line in
                                 _A2ML.strip("\n").splitlines()), "    /end A2ML"]


_CMD_ENUM = ",\n".join(f'        "{n}" = 0x{c:02X}' for n, c in (
    ("GET_COMM_MODE_INFO", 0xFB), ("GET_ID", 0xFA), ("SET_REQUEST", 0xF9),
    ("GET_SEED", 0xF8), ("UNLOCK", 0xF7), ("SET_MTA", 0xF6), ("UPLOAD", 0xF5),
    ("SHORT_UPLOAD", 0xF4), ("BUILD_CHECKSUM", 0xF3), ("TRANSPORT_LAYER_CMD", 0xF2),
    ("USER_CMD", 0xF1), ("DOWNLOAD", 0xF0), ("DOWNLOAD_NEXT", 0xEF), ("DOWNLOAD_MAX", 0xEE),
    ("SHORT_DOWNLOAD", 0xED), ("MODIFY_BITS", 0xEC), ("SET_CAL_PAGE", 0xEB),
    ("GET_CAL_PAGE", 0xEA), ("GET_PAG_PROCESSOR_INFO", 0xE9), ("GET_SEGMENT_INFO", 0xE8),
    ("GET_PAGE_INFO", 0xE7), ("SET_SEGMENT_MODE", 0xE6), ("GET_SEGMENT_MODE", 0xE5),
    ("COPY_CAL_PAGE", 0xE4), ("CLEAR_DAQ_LIST", 0xE3), ("SET_DAQ_PTR", 0xE2),
    ("WRITE_DAQ", 0xE1), ("SET_DAQ_LIST_MODE", 0xE0), ("GET_DAQ_LIST_MODE", 0xDF),
    ("START_STOP_DAQ_LIST", 0xDE), ("START_STOP_SYNCH", 0xDD), ("GET_DAQ_CLOCK", 0xDC),
    ("READ_DAQ", 0xDB), ("GET_DAQ_PROCESSOR_INFO", 0xDA), ("GET_DAQ_RESOLUTION_INFO", 0xD9),
    ("GET_DAQ_LIST_INFO", 0xD8), ("GET_DAQ_EVENT_INFO", 0xD7), ("FREE_DAQ", 0xD6),
    ("ALLOC_DAQ", 0xD5), ("ALLOC_ODT", 0xD4), ("ALLOC_ODT_ENTRY", 0xD3),
    ("PROGRAM_START", 0xD2), ("PROGRAM_CLEAR", 0xD1), ("PROGRAM", 0xD0),
    ("PROGRAM_RESET", 0xCF), ("GET_PGM_PROCESSOR_INFO", 0xCE), ("GET_SECTOR_INFO", 0xCD),
    ("PROGRAM_PREPARE", 0xCC), ("PROGRAM_FORMAT", 0xCB), ("PROGRAM_NEXT", 0xCA),
    ("PROGRAM_MAX", 0xC9), ("PROGRAM_VERIFY", 0xC8)))

_UNIT_ENUM = ", ".join(f'"{n}" = {c}' for n, c, _ns in TIME_UNITS)

_ACCESS = {what: ", ".join(f'"{what}_{k}" = {i}' for i, k in enumerate(kinds)) for what, kinds in (
    ("ECU_ACCESS", ("NOT_ALLOWED", "WITHOUT_XCP_ONLY", "WITH_XCP_ONLY", "DONT_CARE")),
    ("XCP_READ_ACCESS", ("NOT_ALLOWED", "WITHOUT_ECU_ONLY", "WITH_ECU_ONLY", "DONT_CARE")),
    ("XCP_WRITE_ACCESS", ("NOT_ALLOWED", "WITHOUT_ECU_ONLY", "WITH_ECU_ONLY", "DONT_CARE")))}

# Written for rbfctl from the ASAM XCP 1.x IF_DATA structure: its common part and XCP on
# CAN, without the flash programming block (PGM) and the other transport layers, which
# this slave does not have. uchar, uint, ulong: 8, 16 and 32 bits.
_A2ML = f"""
/* rbfctl: IF_DATA XCP, the XCP 1.x common parameters and XCP on CAN */
struct Protocol_Layer {{
  uint;    /* protocol layer version, 0x0100 for 1.0 */
  uint;    /* T1, ms: a command's answer */
  uint;    /* T2, ms */
  uint;    /* T3, ms */
  uint;    /* T4, ms */
  uint;    /* T5, ms */
  uint;    /* T6, ms */
  uint;    /* T7, ms */
  uchar;   /* MAX_CTO */
  uint;    /* MAX_DTO */
  enum {{ "BYTE_ORDER_MSB_LAST" = 0, "BYTE_ORDER_MSB_FIRST" = 1 }};
  enum {{ "ADDRESS_GRANULARITY_BYTE" = 1, "ADDRESS_GRANULARITY_WORD" = 2,
         "ADDRESS_GRANULARITY_DWORD" = 4 }};
  taggedstruct {{
    ("OPTIONAL_CMD" enum {{
{_CMD_ENUM}
    }})*;
    "COMMUNICATION_MODE_SUPPORTED" taggedunion {{
      "BLOCK" taggedstruct {{
        "SLAVE";
        "MASTER" struct {{
          uchar;   /* MAX_BS */
          uchar;   /* MIN_ST */
        }};
      }};
      "INTERLEAVED" uchar;   /* QUEUE_SIZE */
    }};
    "SEED_AND_KEY_EXTERNAL_FUNCTION" char[256];   /* the seed & key library's file */
  }};
}};

struct Daq {{
  enum {{ "STATIC" = 0, "DYNAMIC" = 1 }};
  uint;    /* MAX_DAQ */
  uint;    /* MAX_EVENT_CHANNEL */
  uchar;   /* MIN_DAQ */
  enum {{ "OPTIMISATION_TYPE_DEFAULT" = 0, "OPTIMISATION_TYPE_ODT_TYPE_16" = 1,
         "OPTIMISATION_TYPE_ODT_TYPE_32" = 2, "OPTIMISATION_TYPE_ODT_TYPE_64" = 3,
         "OPTIMISATION_TYPE_ODT_TYPE_ALIGNMENT" = 4,
         "OPTIMISATION_TYPE_MAX_ENTRY_SIZE" = 5 }};
  enum {{ "ADDRESS_EXTENSION_FREE" = 0, "ADDRESS_EXTENSION_ODT" = 1,
         "ADDRESS_EXTENSION_DAQ" = 3 }};
  enum {{ "IDENTIFICATION_FIELD_TYPE_ABSOLUTE" = 0,
         "IDENTIFICATION_FIELD_TYPE_RELATIVE_BYTE" = 1,
         "IDENTIFICATION_FIELD_TYPE_RELATIVE_WORD" = 2,
         "IDENTIFICATION_FIELD_TYPE_RELATIVE_WORD_ALIGNED" = 3 }};
  enum {{ "GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE" = 1, "GRANULARITY_ODT_ENTRY_SIZE_DAQ_WORD" = 2,
         "GRANULARITY_ODT_ENTRY_SIZE_DAQ_DWORD" = 4,
         "GRANULARITY_ODT_ENTRY_SIZE_DAQ_DLONG" = 8 }};
  uchar;   /* MAX_ODT_ENTRY_SIZE_DAQ */
  enum {{ "NO_OVERLOAD_INDICATION" = 0, "OVERLOAD_INDICATION_PID" = 1,
         "OVERLOAD_INDICATION_EVENT" = 2 }};
  taggedstruct {{
    "PRESCALER_SUPPORTED";
    "RESUME_SUPPORTED";
    block "STIM" struct {{
      enum {{ "GRANULARITY_ODT_ENTRY_SIZE_STIM_BYTE" = 1,
             "GRANULARITY_ODT_ENTRY_SIZE_STIM_WORD" = 2,
             "GRANULARITY_ODT_ENTRY_SIZE_STIM_DWORD" = 4,
             "GRANULARITY_ODT_ENTRY_SIZE_STIM_DLONG" = 8 }};
      uchar;   /* MAX_ODT_ENTRY_SIZE_STIM */
      taggedstruct {{ "BIT_STIM_SUPPORTED"; }};
    }};
    block "TIMESTAMP_SUPPORTED" struct {{
      uint;    /* TIMESTAMP_TICKS */
      enum {{ "NO_TIME_STAMP" = 0, "SIZE_BYTE" = 1, "SIZE_WORD" = 2, "SIZE_DWORD" = 4 }};
      enum {{ {_UNIT_ENUM} }};
      taggedstruct {{ "TIMESTAMP_FIXED"; }};
    }};
    "PID_OFF_SUPPORTED";
    (block "DAQ_LIST" struct {{
      uint;    /* DAQ_LIST_NUMBER */
      taggedstruct {{
        "DAQ_LIST_TYPE" enum {{ "DAQ" = 1, "STIM" = 2, "DAQ_STIM" = 3 }};
        "MAX_ODT" uchar;
        "MAX_ODT_ENTRIES" uchar;
        "FIRST_PID" uchar;
        "EVENT_FIXED" uint;
        block "PREDEFINED" taggedstruct {{
          (block "ODT" struct {{
            uchar;   /* ODT number */
            taggedstruct {{
              ("ODT_ENTRY" struct {{
                uchar;   /* ODT entry number */
                ulong;   /* address */
                uchar;   /* address extension */
                uchar;   /* size */
                uchar;   /* bit offset */
              }})*;
            }};
          }})*;
        }};
      }};
    }})*;
    (block "EVENT" struct {{
      char[101];   /* name */
      char[9];     /* short name */
      uint;        /* EVENT_CHANNEL_NUMBER */
      enum {{ "DAQ" = 1, "STIM" = 2, "DAQ_STIM" = 3 }};
      uchar;       /* MAX_DAQ_LIST */
      uchar;       /* TIME_CYCLE */
      uchar;       /* TIME_UNIT, as in TIMESTAMP_SUPPORTED: 0 1 ns .. 9 1 s */
      uchar;       /* PRIORITY */
    }})*;
  }};
}};

taggedunion Daq_Event {{
  "FIXED_EVENT_LIST" taggedstruct {{ ("EVENT" uint)*; }};
  "VARIABLE" taggedstruct {{
    block "AVAILABLE_EVENT_LIST" taggedstruct {{ ("EVENT" uint)*; }};
    block "DEFAULT_EVENT_LIST" taggedstruct {{ ("EVENT" uint)*; }};
  }};
}};

struct Pag {{
  uchar;   /* MAX_SEGMENTS */
  taggedstruct {{ "FREEZE_SUPPORTED"; }};
}};

struct Segment {{
  uchar;   /* SEGMENT_NUMBER */
  uchar;   /* pages */
  uchar;   /* ADDRESS_EXTENSION */
  uchar;   /* COMPRESSION_METHOD */
  uchar;   /* ENCRYPTION_METHOD */
  taggedstruct {{
    block "CHECKSUM" struct {{
      enum {{ "XCP_ADD_11" = 1, "XCP_ADD_12" = 2, "XCP_ADD_14" = 3, "XCP_ADD_22" = 4,
             "XCP_ADD_24" = 5, "XCP_ADD_44" = 6, "XCP_CRC_16" = 7, "XCP_CRC_16_CITT" = 8,
             "XCP_CRC_32" = 9, "XCP_USER_DEFINED" = 255 }};
      taggedstruct {{
        "MAX_BLOCK_SIZE" ulong;
        "EXTERNAL_FUNCTION" char[256];
      }};
    }};
    (block "PAGE" struct {{
      uchar;   /* PAGE_NUMBER */
      enum {{ {_ACCESS["ECU_ACCESS"]} }};
      enum {{ {_ACCESS["XCP_READ_ACCESS"]} }};
      enum {{ {_ACCESS["XCP_WRITE_ACCESS"]} }};
      taggedstruct {{ "INIT_SEGMENT" uchar; }};   /* the segment that initialises it */
    }})*;
    (block "ADDRESS_MAPPING" struct {{
      ulong;   /* source address */
      ulong;   /* destination address */
      ulong;   /* length */
    }})*;
    "PGM_VERIFY" ulong;
  }};
}};

taggedstruct Common_Parameters {{
  block "PROTOCOL_LAYER" struct Protocol_Layer;
  block "SEGMENT" struct Segment;
  block "DAQ" struct Daq;
  block "PAG" struct Pag;
  block "DAQ_EVENT" taggedunion Daq_Event;
}};

struct CAN_Parameters {{
  uint;    /* XCP on CAN version, 0x0100 for 1.0 */
  taggedstruct {{
    "CAN_ID_BROADCAST" ulong;
    "CAN_ID_MASTER" ulong;   /* commands */
    "CAN_ID_SLAVE" ulong;    /* responses, events, DAQ */
    "BAUDRATE" ulong;        /* bit/s */
    "SAMPLE_POINT" uchar;    /* % of a bit */
    "SAMPLE_RATE" enum {{ "SINGLE" = 1, "TRIPLE" = 3 }};
    "BTL_CYCLES" uchar;
    "SJW" uchar;
    "SYNC_EDGE" enum {{ "SINGLE" = 1, "DUAL" = 2 }};
    "MAX_DLC_REQUIRED";      /* the master pads every command to 8 bytes */
    (block "DAQ_LIST_CAN_ID" struct {{
      uint;    /* DAQ_LIST_NUMBER */
      taggedstruct {{
        "VARIABLE";
        "FIXED" ulong;
      }};
    }})*;
  }};
}};

block "IF_DATA" taggedunion if_data {{
  "XCP" struct {{
    taggedstruct Common_Parameters;   /* the defaults */
    taggedstruct {{
      block "XCP_ON_CAN" struct {{
        struct CAN_Parameters;
        taggedstruct Common_Parameters;   /* what CAN changes of the defaults */
      }};
    }};
  }};
}};
"""
