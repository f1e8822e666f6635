"""The kernels' flat vectors: where each state, parameter and output number lives.

Every slot of every vector is listed once, in the C kernel's ``fieldahrs_layout.h``
(``fmu_src/native/``; an installed package keeps a copy next to this module), which
``fieldahrs_kernel.h`` turns into its ``FA_*`` offsets and structs; this module reads the same
lines, so that the Python reference and the kernel cannot disagree on an offset.  A block is a run
of slots; it starts its vector at 0, or follows another block (its ``after``) in the same vector::

    from .layout import FM_STATE
    _PP = FM_STATE.PP          # the offset of P in FM's state vector (3)
    FM_STATE.size              # the block's numbers (57)
    FM_STATE.length("PP")      # the slot's numbers (6)

:data:`BLOCKS` maps each block's name to its :class:`Block`, :data:`SIZES` each vector's size name
(``FM_STATE_SIZE``, ...; also attributes of this module) to its size, :data:`OFFSETS` each C name
(``FA_FM_PP``) to its offset, :data:`CONSTANTS` the constants the list defines (``FA_FMQ_HCAP``).
"""
import ast
import operator
import pathlib
import re

__all__ = ["Block", "BLOCKS", "SIZES", "OFFSETS", "CONSTANTS", "FILE", "read"]

_NAME = "fieldahrs_layout.h"
_HERE = pathlib.Path(__file__).resolve().parent
#: where the list is looked for: next to this module (an installed package), then the kernel's
#: sources (a source checkout, an editable install)
_PLACES = (_HERE / _NAME, _HERE.parent / "native" / _NAME)

_CONST = re.compile(r"^#define (FA_\w+) (.+?)\s*$")
_LIST = re.compile(r"^#define FA_LAYOUT_(\w+)\(VEC, ONE\)")
_VEC = re.compile(r'^\s*VEC\((\w+), (\w+), ([^,]+), (\w+), "([^"]*)"\)\s*\\?$')
_ONE = re.compile(r'^\s*ONE\((\w+), (\w+), (\w+), "([^"]*)"\)\s*\\?$')
_BLOCK = re.compile(r"^\s*BLOCK\((\w+), (\w+), (\w+)\)\s*\\?$")
_VECTOR = re.compile(r"^\s*VECTOR\((\w+), (\w+)\)\s*\\?$")
_ARITH = re.compile(r"[0-9\s()+*-]+")
_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul}


class Block:
    """One block of a flat vector: its slots' offsets as attributes (``block.PP``), in the whole
    vector (``base`` added).

    Attributes
    ----------
    name, after, type : str
        The block's name, the block it follows (``"NONE"``: it starts its vector) and its C struct.
    base, size, end : int
        Its first offset, its numbers, and the offset after it.
    slots : dict
        NAME -> (offset, numbers, prefix, field, description), in order.
    """

    def __init__(self, name, after, ctype, base, slots):
        self.name, self.after, self.type, self.base = name, after, ctype, base
        self.slots = {}
        k = base
        for prefix, name_, n, field, doc in slots:
            if name_ in self.slots:
                raise RuntimeError(f"{_NAME}: slot {name_} twice in block {name}")
            self.slots[name_] = (k, n, prefix, field, doc)
            setattr(self, name_, k)
            k += n
        self.end = k
        self.size = k - base

    def offsets(self, *names):
        """The offsets of the slots ``names``, as a tuple (``_Q, _E = FMQ_STATE.offsets("Q", "E")``)."""
        return tuple(self.slots[n][0] for n in names)

    def length(self, name):
        """The numbers of slot ``name``."""
        return self.slots[name][1]

    def __repr__(self):
        return f"<Block {self.name}: {self.base}..{self.end - 1}, {len(self.slots)} slots>"


def _value(text, known, where):
    expr = re.sub(r"\bFA_\w+\b", lambda m: str(known[m.group(0)]) if m.group(0) in known else m.group(0), text)
    if not _ARITH.fullmatch(expr):
        raise RuntimeError(f"{where}: {text!r} is not an integer expression of the list's constants")
    return _arith(ast.parse(expr.strip(), mode="eval").body)


def _arith(node):
    """An integer expression of +, - and * (the list's sizes), evaluated."""
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return node.value
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_arith(node.left), _arith(node.right))
    raise RuntimeError(f"{_NAME}: {ast.unparse(node)!r} is not an integer expression")


def read(path):
    """Parse a layout list: ``(blocks, sizes, constants)`` (see the module's docstring)."""
    lines = pathlib.Path(path).read_text().splitlines()
    constants, lists, table, vectors = {}, {}, [], []
    i = 0
    while i < len(lines):
        line = lines[i]
        m = _LIST.match(line) or re.match(r"^#define FA_LAYOUT_(BLOCKS|VECTORS)\(\w+\)", line)
        if m:
            body = []
            while lines[i].endswith("\\"):
                i += 1
                body.append((i + 1, lines[i]))
            if m.re is _LIST:
                slots = []
                for no, text in body:
                    v, o = _VEC.match(text), _ONE.match(text)
                    if v:
                        p, n, size, f, d = v.groups()
                        slots.append((p, n, _value(size, constants, f"{_NAME}:{no}"), f, d))
                    elif o:
                        p, n, f, d = o.groups()
                        slots.append((p, n, 1, f, d))
                    else:
                        raise RuntimeError(f"{_NAME}:{no}: not a slot line: {text.strip()!r}")
                lists[m.group(1)] = slots
            else:
                pat = _BLOCK if m.group(1) == "BLOCKS" else _VECTOR
                for no, text in body:
                    row = pat.match(text)
                    if not row:
                        raise RuntimeError(f"{_NAME}:{no}: not a {m.group(1)[:-1].lower()} line: {text.strip()!r}")
                    (table if pat is _BLOCK else vectors).append(row.groups())
        else:
            c = _CONST.match(line)
            if c and not c.group(1).startswith("FA_LAYOUT") and c.group(2).strip():
                constants[c.group(1)] = _value(c.group(2), constants, f"{_NAME}:{i + 1}")
        i += 1
    blocks = {}
    for name, after, ctype in table:
        if after != "NONE" and after not in blocks:
            raise RuntimeError(f"{_NAME}: block {name} follows {after}, which is not listed before it")
        if name not in lists:
            raise RuntimeError(f"{_NAME}: block {name} has no list FA_LAYOUT_{name}")
        blocks[name] = Block(name, after, ctype, blocks[after].end if after != "NONE" else 0, lists[name])
    sizes = {}
    _VECTORS[:] = vectors
    for size, last in vectors:
        if last not in blocks:
            raise RuntimeError(f"{_NAME}: vector {size} ends with block {last}, which is not listed")
        sizes[size] = blocks[last].end
    return blocks, sizes, constants


#: the vectors as listed: (size name, last block)
_VECTORS = []


def _find():
    for p in _PLACES:
        if p.is_file():
            return p
    raise RuntimeError(f"the kernels' layout list {_NAME} is missing: looked for "
                       + " and ".join(str(p) for p in _PLACES) + " (a broken install: reinstall fieldahrs)")


#: the list read
FILE = _find()
BLOCKS, SIZES, CONSTANTS = read(FILE)
OFFSETS = {f"FA_{s[2]}_{n}": s[0] for b in BLOCKS.values() for n, s in b.slots.items()}
globals().update(BLOCKS)
globals().update(SIZES)
