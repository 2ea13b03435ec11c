// Decoding the page's packed arrays (base64 of little-endian typed arrays).

export function bytes(b64) {
  const s = atob(b64);
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}

export const f32 = (b64) => new Float32Array(bytes(b64).buffer);
export const u16 = (b64) => new Uint16Array(bytes(b64).buffer);
export const u32 = (b64) => new Uint32Array(bytes(b64).buffer);

// Rows of a joint-major array: `rows` arrays of `count` values.
export function rows(values, count) {
  const out = [];
  for (let r = 0; r * count < values.length; r++) out.push(values.subarray(r * count, (r + 1) * count));
  return out;
}

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}
