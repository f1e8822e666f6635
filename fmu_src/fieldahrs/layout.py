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
import os

__all__ = ["Block", "BLOCKS", "SIZES", "OFFSETS", "CONSTANTS", "FILE", "read"]

_NAME = "fieldahrs_layout.h"
_HERE = os.path.dirname(os.path.realpath(__file__))
#: where the list is looked for: next to this module (an installed package), then the kernel's
#: sources (a source checkout, an editable install)
_PLACES = (os.path.join(_HERE, _NAME), os.path.join(os.path.dirname(_HERE), "native", _NAME))
# (parsed with str methods alone: ``re``, ``ast`` and ``pathlib`` import enum, which the first use
# must not pay for, tests/test_first_use.py)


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


def _ident(c):
    return c.isalnum() or c == "_"


def _tokens(text, where):
    """The tokens of an integer expression: ints, names (FA_...), and the characters + - * ( )."""
    out, i = [], 0
    while i < len(text):
        c = text[i]
        if c.isspace():
            i += 1
        elif c.isdigit() or _ident(c):
            j = i
            while j < len(text) and _ident(text[j]):
                j += 1
            w = text[i:j]
            out.append(int(w) if w.isdigit() else w)
            i = j
        elif c in "+-*()":
            out.append(c)
            i += 1
        else:
            raise RuntimeError(f"{where}: {text!r} is not an integer expression of the list's constants")
    return out


def _value(text, known, where):
    """An integer expression of +, -, * and parentheses over ints and the list's constants, by a
    small recursive descent."""
    tokens = [known.get(t, t) if isinstance(t, str) and t.startswith("FA_") else t for t in _tokens(text, where)]
    pos = [0]

    def peek():
        return tokens[pos[0]] if pos[0] < len(tokens) else None

    def take():
        pos[0] += 1
        return tokens[pos[0] - 1]

    def atom():
        t = take() if peek() is not None else None
        if type(t) is int:
            return t
        if t == "-":
            return -atom()
        if t == "(":
            v = expression()
            if peek() != ")":
                raise RuntimeError(f"{where}: {text!r}: unbalanced parentheses")
            take()
            return v
        raise RuntimeError(f"{where}: {text!r} is not an integer expression of the list's constants")

    def term():
        v = atom()
        while peek() == "*":
            take()
            v *= atom()
        return v

    def expression():
        v = term()
        while peek() in ("+", "-"):
            v = v + term() if take() == "+" else v - term()
        return v

    v = expression()
    if pos[0] != len(tokens):
        raise RuntimeError(f"{where}: {text!r} is not an integer expression of the list's constants")
    return v


def _call(text, macro):
    """The arguments of ``MACRO(a, b, "text")`` (a list line, its trailing backslash stripped), the
    quoted last one without its quotes; None if the line is not that macro's."""
    t = text.strip()
    if t.endswith("\\"):
        t = t[:-1].rstrip()
    if not (t.startswith(macro + "(") and t.endswith(")")):
        return None
    body = t[len(macro) + 1:-1]
    doc = None
    if body.endswith('"'):
        q = body.find('"')
        if q == len(body) - 1:
            return None
        body, doc = body[:q].rstrip(), body[q + 1:-1]
        if '"' in doc:
            return None
        if not body.endswith(","):
            return None
        body = body[:-1]
    args = [x.strip() for x in body.split(",")]
    if any(not x for x in args):
        return None
    return args + ([doc] if doc is not None else [])


def _is_name(w):
    return bool(w) and all(_ident(c) for c in w) and not w[0].isdigit()


def read(path):
    """Parse a layout list: ``(blocks, sizes, constants)`` (see the module's docstring)."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    constants, lists, table, vectors = {}, {}, [], []
    i = 0
    while i < len(lines):
        line = lines[i]
        head = line.split("(", 1)[0] if line.startswith("#define FA_LAYOUT_") else ""
        kind = head[len("#define FA_LAYOUT_"):] if head else ""
        if kind and line.rstrip().endswith("\\"):
            if kind in lists or (kind == "BLOCKS" and table) or (kind == "VECTORS" and vectors):
                raise RuntimeError(f"{_NAME}:{i + 1}: FA_LAYOUT_{kind} defined twice")
            body = []
            while lines[i].rstrip().endswith("\\"):
                i += 1
                if i == len(lines):
                    raise RuntimeError(f"{_NAME}:{i}: the file ends inside FA_LAYOUT_{kind}")
                body.append((i + 1, lines[i]))
            if kind not in ("BLOCKS", "VECTORS"):
                lists[kind] = []
            for no, text in body:
                where = f"{_NAME}:{no}"
                if kind == "BLOCKS" or kind == "VECTORS":
                    macro = "BLOCK" if kind == "BLOCKS" else "VECTOR"
                    row = _call(text, macro)
                    if row is None or len(row) != (3 if kind == "BLOCKS" else 2) or not all(map(_is_name, row)):
                        raise RuntimeError(f"{where}: not a {macro.lower()} line: {text.strip()!r}")
                    (table if kind == "BLOCKS" else vectors).append(tuple(row))
                    continue
                v, o = _call(text, "VEC"), _call(text, "ONE")
                if v is not None and len(v) == 5 and _is_name(v[0]) and _is_name(v[1]) and _is_name(v[3]):
                    lists[kind].append((v[0], v[1], _value(v[2], constants, where), v[3], v[4]))
                elif o is not None and len(o) == 4 and all(map(_is_name, o[:3])):
                    lists[kind].append((o[0], o[1], 1, o[2], o[3]))
                else:
                    raise RuntimeError(f"{where}: not a slot line: {text.strip()!r}")
        elif line.strip().startswith(("VEC(", "ONE(", "BLOCK(", "VECTOR(")):
            raise RuntimeError(f"{_NAME}:{i + 1}: a list line outside a list (a blank after the backslash "
                               f"before it?): {line.strip()!r}")
        elif line.startswith("#define FA_") and not line.startswith("#define FA_LAYOUT"):
            parts = line[len("#define "):].split(None, 1)
            if len(parts) == 2 and _is_name(parts[0]) and parts[1].strip():
                constants[parts[0]] = _value(parts[1].strip(), constants, f"{_NAME}:{i + 1}")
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
        if os.path.isfile(p):
            return p
    raise RuntimeError(f"the kernels' layout list {_NAME} is missing: looked for "
                       + " and ".join(str(p) for p in _PLACES) + " (a broken install: reinstall fieldahrs)")


#: the list read
FILE = _find()
BLOCKS, SIZES, CONSTANTS = read(FILE)
OFFSETS = {f"FA_{s[2]}_{n}": s[0] for b in BLOCKS.values() for n, s in b.slots.items()}
globals().update(BLOCKS)
globals().update(SIZES)
