"""The assembler: encodings by the PDP-9's field layout, checked against SIMH's own reading."""

import pytest

from hydroservo.computer import feel2_code, feel_code, simh9
from hydroservo.computer import macro9 as m

_NO_PDP9 = pytest.mark.skipif(
    simh9.find_pdp9() is None,
    reason="SIMH's PDP-9 simulator is absent (apt-get install simh gives /usr/bin/pdp9)")


def needs_pdp9(test):
    """A test that runs SIMH's PDP-9: skipped where it is absent, and in the slow tier (each
    run of the machine is a process of its own)."""
    return pytest.mark.slow(_NO_PDP9(test))


def words(src):
    return m.assemble(src).words


def test_memory_reference_is_opcode_indirect_bit_and_13_bit_address():
    w = words("        LAC X\n        TAD* X\nX       5\n")
    assert w[0o100] == 0o200000 | 0o102
    assert w[0o101] == 0o340000 | 0o20000 | 0o102
    assert w[0o102] == 5


def test_operate_micro_instructions_combine_by_or():
    w = words("        SMA SZA\n        CLA CMA\n")
    assert w[0o100] == m.OPERATE["SMA"] | m.OPERATE["SZA"] == 0o740300
    assert w[0o101] == 0o750001


def test_law_minus_one_is_all_ones_and_eae_shift_counts_fill_the_low_bits():
    w = words("N=6\n        LAW -1\n        LRSS N\n        LLSS 2\n")
    assert w[0o100] == 0o777777
    assert w[0o101] == 0o660506
    assert w[0o102] == 0o660602


def test_dot_is_the_current_location_and_labels_resolve_forward():
    w = words("        JMP .-1\n        JMP L\nL       0\n")
    assert w[0o100] == 0o600000 | 0o77
    assert w[0o101] == 0o600000 | 0o102


def test_literals_are_pooled_once_at_ltorg():
    p = m.assemble("        TAD (1)\n        LAC (1)\n        AND (7774)\n        .LTORG\n")
    assert p.words[0o103] == 1 and p.words[0o104] == 0o7774
    assert p.words[0o100] & 0o17777 == p.words[0o101] & 0o17777 == 0o103


def test_negative_data_word_is_its_18_bit_twos_complement():
    w = words("        -1\n        -400000\n")
    assert w[0o100] == 0o777777 and w[0o101] == 0o400000


@pytest.mark.parametrize(("src", "says"), [
    ("        LAC Y\n", "undefined symbol Y"),
    ("        LAC 9\n", "not an octal number"),
    ("        LAC 20000\n", "13-bit"),
    ("        LRSS 100\n", "6-bit"),
    ("        LAW 20000\n", "13-bit"),
    ("        SZA LAC\n", "not an operate"),
    ("        SZA* X\n", "indirect"),
    ("X       0\nX       1\n", "defined twice"),
    ("        TAD (1)\n", "LTORG"),
    ("MULS    0\n", "name of an instruction"),
])
def test_bad_source_is_refused_naming_the_line(src, says):
    with pytest.raises(m.AssemblyError, match=says) as err:
        m.assemble(src, "prog")
    assert "prog:" in str(err.value)


def test_listing_shows_address_word_and_source():
    text = m.listing(m.assemble("START   LAC (5)\n        .LTORG\n        .END START\n"))
    assert "00100  200101  START   LAC (5)" in text
    assert "00101  000005" in text


def _expected_simh_text(program, source_body, address_here):
    """How SIMH's examine -m should print a statement's word, from the source alone."""
    head, _, rest = source_body.partition(" ")
    op = head.rstrip("*")
    rest = rest.strip()
    if op in m.MEMORY_REFERENCE:
        if rest == ".-1":
            return f"{head} {address_here - 1:o}"
        value = program.symbols.get(rest, None)
        address = int(rest, 8) if value is None else value
        return f"{head} {address:o}"
    if op in m.EAE_SHIFTS:
        value = program.symbols.get(rest, None)
        return f"{op} {(int(rest, 8) if value is None else value):o}"
    if op in feel_code.DEVICE_IOTS:
        return f"IOT {feel_code.DEVICE_IOTS[op] & 0o17777:o}"
    if op == "LAW":
        return f"LAW {int(rest) & 0o17777:o}"
    return " ".join([op, *rest.split()])


@needs_pdp9
@pytest.mark.parametrize("assemble", [feel_code.assemble_feel, feel2_code.assemble_feel2],
                         ids=["FEEL", "FEEL2"])
def test_every_instruction_of_feel_reads_back_as_its_mnemonic_in_simh(assemble):
    """SIMH's disassembler, written from DEC's manuals apart from this assembler, reads each
    instruction word of the FEEL code (and of FEEL2's: its MUL, DIV, LMQ, ALS, SAD, RAR...)
    as the mnemonic and address the source wrote."""
    program = assemble()
    shown = simh9.simh_disassemble(program.words)
    checked = 0
    for address, word, text in program.lines:
        if address is None or word is None or text.lstrip().startswith("("):
            continue
        body = text.split("/", 1)[0]
        body = body.split(None, 1)[1] if not body[0].isspace() else body.strip()
        head = body.split()[0].rstrip("*")
        if head not in m.PERMANENT_SYMBOLS and head not in feel_code.DEVICE_IOTS:
            continue  # a data word
        expected = _expected_simh_text(program, body.strip(), address)
        if head in m.OPERATE:  # micro-instructions print in SIMH's own order
            assert sorted(shown[address].split()) == sorted(expected.split()), text
        else:
            assert shown[address] == expected, text
        checked += 1
    assert checked > 200
