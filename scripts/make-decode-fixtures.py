#!/usr/bin/env python3
"""Generates tests/fixtures/decode/: small PNG, JPEG and BMP files covering the variants the decoders handle.

    python3 scripts/make-decode-fixtures.py      # needs Pillow and numpy

PNG files are written by hand here (every colour type and bit depth, palette and tRNS, Adam7, all five filters),
BMP files mostly too (core and V1-V5 headers, palettes, RLE4/RLE8 with deltas, 16/24/32-bit, bit fields, top-down,
and malformed ones), JPEG files by Pillow (baseline, progressive, subsampling, gray, CMYK, restart markers).
tests/fixtures/decode/expected.csv holds, for each file, the size and FNV-1a 64 hash of the RGBA8 pixels (or
`error`) that the `image` 0.25 based decoder produces; tests/decode_fixtures.rs checks that decoding still produces
exactly those bytes. Re-running the script rewrites the files (JPEG bytes
depend on Pillow's libjpeg), after which expected.csv would have to be re-derived from a trusted decoder.
"""
import os
import struct
import zlib

import numpy as np
from PIL import Image

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures", "decode")
os.makedirs(OUT, exist_ok=True)

# ---- PNG and JPEG
rng=np.random.default_rng(7)
W,H=37,29

def chunk(t,d): return struct.pack('>I',len(d))+t+d+struct.pack('>I',zlib.crc32(t+d)&0xffffffff)

def pack_rows(arr, bits, channels):
    # arr: H x W x C ints
    h,w=arr.shape[:2]
    rows=[]
    for y in range(h):
        vals=arr[y].reshape(-1)
        if bits==16:
            b=b''.join(struct.pack('>H',int(v)) for v in vals)
        elif bits==8:
            b=bytes(int(v) for v in vals)
        else:
            per=8//bits; b=bytearray()
            for i in range(0,len(vals),per):
                byte=0
                for j in range(per):
                    v=int(vals[i+j]) if i+j<len(vals) else 0
                    byte|=v<<(8-bits*(j+1))
                b.append(byte)
            b=bytes(b)
        rows.append(b)
    return rows

def filt(rows, bpp, ftype):
    out=b''; prev=bytes(len(rows[0])) if rows else b''
    for r in rows:
        ft=ftype if ftype>=0 else int(rng.integers(0,5))
        f=bytearray(len(r))
        for i in range(len(r)):
            a=r[i-bpp] if i>=bpp else 0; b=prev[i]; c=prev[i-bpp] if i>=bpp else 0
            if ft==0: p=0
            elif ft==1: p=a
            elif ft==2: p=b
            elif ft==3: p=(a+b)//2
            else:
                pa=abs(b-c); pb=abs(a-c); pc=abs(a+b-2*c)
                p=a if pa<=pb and pa<=pc else (b if pb<=pc else c)
            f[i]=(r[i]-p)&255
        out+=bytes([ft])+bytes(f); prev=r
    return out

ADAM=[(0,0,8,8),(4,0,8,8),(0,4,4,8),(2,0,4,4),(0,2,2,4),(1,0,2,2),(0,1,1,2)]
def png(name, arr, ct, bits, interlace=False, plte=None, trns=None, ftype=-1):
    ch={0:1,2:3,3:1,4:2,6:4}[ct]
    bpp=max(1,ch*bits//8)
    h,w=arr.shape[:2]
    if interlace:
        data=b''
        for (x0,y0,dx,dy) in ADAM:
            sub=arr[y0::dy, x0::dx]
            if sub.shape[0]==0 or sub.shape[1]==0: continue
            data+=filt(pack_rows(sub,bits,ch),bpp,ftype)
    else:
        data=filt(pack_rows(arr,bits,ch),bpp,ftype)
    s=b'\x89PNG\r\n\x1a\n'+chunk(b'IHDR',struct.pack('>IIBBBBB',w,h,bits,ct,0,0,1 if interlace else 0))
    if plte is not None: s+=chunk(b'PLTE',bytes(int(v) for v in plte))
    if trns is not None: s+=chunk(b'tRNS',trns)
    comp=zlib.compress(data,6)
    # split IDAT in two
    k=len(comp)//2
    s+=chunk(b'IDAT',comp[:k])+chunk(b'IDAT',comp[k:])+chunk(b'IEND',b'')
    open(os.path.join(OUT,name),'wb').write(s)

for il in (False,True):
    sfx='_i' if il else ''
    for bits in (1,2,4,8,16):
        a=rng.integers(0,2**bits,(H,W,1))
        png(f'gray{bits}{sfx}.png',a,0,bits,il)
        png(f'gray{bits}_trns{sfx}.png',a,0,bits,il,trns=struct.pack('>H',int(a[3,3,0])))
        if bits<=8:
            n=2**bits
            pal=rng.integers(0,256,n*3)
            png(f'pal{bits}{sfx}.png',a,3,bits,il,plte=pal)
            png(f'pal{bits}_trns{sfx}.png',a,3,bits,il,plte=pal,trns=bytes(int(v) for v in rng.integers(0,256,max(1,n//2))))
    for bits in (8,16):
        a=rng.integers(0,2**bits,(H,W,2)); png(f'ga{bits}{sfx}.png',a,4,bits,il)
        a=rng.integers(0,2**bits,(H,W,3)); png(f'rgb{bits}{sfx}.png',a,2,bits,il)
        png(f'rgb{bits}_trns{sfx}.png',a,2,bits,il,trns=b''.join(struct.pack('>H',int(v)) for v in a[5,5]))
        a=rng.integers(0,2**bits,(H,W,4)); png(f'rgba{bits}{sfx}.png',a,6,bits,il)
v8=np.arange(256).reshape(16,16,1)
png('gray8_all.png',v8,0,8,ftype=0)
png('ga8_all.png',np.concatenate([v8,v8[::-1]],axis=2),4,8,ftype=0)

# JPEG via PIL
base=Image.open(os.path.join(OUT,'..','..','..','samples','ocv_stuff_pencil.png')).convert('RGB')
big=base.resize((61,45))
for q in (5,95):
    for ss in (0,1,2):
        big.save(f'{OUT}/j_q{q}_ss{ss}.jpg',quality=q,subsampling=ss)
        big.save(f'{OUT}/j_q{q}_ss{ss}_prog.jpg',quality=q,subsampling=ss,progressive=True)
big.convert('L').save(f'{OUT}/j_gray.jpg',quality=80)
big.convert('L').save(f'{OUT}/j_gray_prog.jpg',quality=80,progressive=True)
big.convert('CMYK').save(f'{OUT}/j_cmyk.jpg',quality=80)
try:
    big.save(f'{OUT}/j_rst.jpg',quality=80,restart_marker_blocks=3)
    big.save(f'{OUT}/j_rst_prog.jpg',quality=80,restart_marker_rows=1,progressive=True)
except Exception as e: print('rst',e)
big.save(f'{OUT}/j_opt.jpg',quality=80,optimize=True)
Image.fromarray(rng.integers(0,256,(24,32,3),dtype=np.uint8)).save(f'{OUT}/j_noise.jpg',quality=90)
Image.fromarray(rng.integers(0,256,(25,33,3),dtype=np.uint8)).save(f'{OUT}/j_noise_odd_420.jpg',quality=90,subsampling=2)

# BMP via PIL
for mode in ('1','L','P','RGB','RGBA'):
    im=big.convert(mode) if mode!='P' else big.convert('P',palette=Image.ADAPTIVE,colors=16)
    im.save(f'{OUT}/b_pil_{mode}.bmp')

# ---- BMP
rng=np.random.default_rng(11)

def fileheader(total, offset): return b'BM'+struct.pack('<IHHI',total,0,0,offset)

def info(w,h,bits,comp,colors=0,size=40,masks=None):
    s=struct.pack('<iiHHIIiiII',w,h,1,bits,comp,0,2835,2835,colors,0)
    hdr=struct.pack('<I',size)+s
    if size>40:
        m=list(masks or [0,0,0,0])+[0]*4
        extra=struct.pack('<IIII',*m[:4])
        hdr+=extra
        hdr=hdr[:size] if size<=56 else hdr
        if size>56:
            hdr+=b'\0'*(size-len(hdr))
        hdr=hdr[:size]
    return hdr

def write(name, hdr, palette, pix, extra_masks=b''):
    off=14+len(hdr)+len(extra_masks)+len(palette)
    data=hdr+extra_masks+palette+pix
    open(os.path.join(OUT,name),'wb').write(fileheader(14+len(data),off)+data)

def rows_pad(rowbytes):
    out=b''
    for r in rowbytes:
        out+=r+b'\0'*((-len(r))%4)
    return out

def packbits(idx,bits):
    out=bytearray(); per=8//bits
    for i in range(0,len(idx),per):
        b=0
        for j in range(per):
            v=int(idx[i+j]) if i+j<len(idx) else 0
            b|=v<<(8-bits*(j+1))
        out.append(b)
    return bytes(out)

W,H=23,13
for bits in (1,2,4,8):
    n=2**bits
    for colors in (0, max(1,n//2+1)):
        nc=colors or n
        pal=b''.join(bytes([int(v) for v in rng.integers(0,256,3)])+b'\0' for _ in range(nc))
        idx=rng.integers(0,n,(H,W))
        pix=rows_pad([packbits(r,bits) for r in idx])
        write(f'b_pal{bits}_c{colors}.bmp',info(W,H,bits,0,colors),pal,pix)
        if bits==8:
            write(f'b_pal8_topdown_c{colors}.bmp',info(W,-H,bits,0,colors),pal,pix)
# core header
for bits in (1,4,8,24):
    hdr=struct.pack('<IHHHH',12,W,H,1,bits)
    if bits<=8:
        n=2**bits
        pal=b''.join(bytes([int(v) for v in rng.integers(0,256,3)]) for _ in range(n))
        idx=rng.integers(0,n,(H,W))
        pix=rows_pad([packbits(r,bits) for r in idx])
    else:
        pal=b''; pix=rows_pad([bytes(int(v) for v in rng.integers(0,256,W*3)) for _ in range(H)])
    write(f'b_core{bits}.bmp',hdr,pal,pix)
# 24 / 32 BI_RGB
pix24=rows_pad([bytes(int(v) for v in rng.integers(0,256,W*3)) for _ in range(H)])
write('b_24.bmp',info(W,H,24,0),b'',pix24)
write('b_24_topdown.bmp',info(W,-H,24,0),b'',pix24)
pix32=b''.join(bytes(int(v) for v in rng.integers(0,256,W*4)) for _ in range(H))
write('b_32.bmp',info(W,H,32,0),b'',pix32)
write('b_32_v5.bmp',info(W,H,32,0,size=124),b'',pix32)
# 16 BI_RGB
pix16=b''.join(b''.join(struct.pack('<H',int(v)) for v in rng.integers(0,65536,W))+b'\0\0'*(W%2) for _ in range(H))
write('b_16.bmp',info(W,H,16,0),b'',pix16)
# bitfields 16 info header (masks after header)
m565=struct.pack('<III',0xF800,0x07E0,0x001F)
write('b_16_565_info.bmp',info(W,H,16,3),b'',pix16,extra_masks=m565)
write('b_16_555_info.bmp',info(W,H,16,3),b'',pix16,extra_masks=struct.pack('<III',0x7C00,0x03E0,0x001F))
write('b_16_565_v2.bmp',info(W,H,16,3,size=52,masks=[0xF800,0x07E0,0x001F,0]),b'',pix16)
write('b_16_4444_v3.bmp',info(W,H,16,3,size=56,masks=[0x0F00,0x00F0,0x000F,0xF000]),b'',pix16)
write('b_16_1555_v5.bmp',info(W,H,16,3,size=124,masks=[0x7C00,0x03E0,0x001F,0x8000]),b'',pix16)
write('b_16_565_v4_topdown.bmp',info(W,-H,16,3,size=108,masks=[0xF800,0x07E0,0x001F,0]),b'',pix16)
# bitfields 32
write('b_32_888_info.bmp',info(W,H,32,3),b'',pix32,extra_masks=struct.pack('<III',0xFF0000,0xFF00,0xFF))
write('b_32_888hi_info.bmp',info(W,H,32,3),b'',pix32,extra_masks=struct.pack('<III',0xFF000000,0xFF0000,0xFF00))
write('b_32_8888_v4.bmp',info(W,H,32,3,size=108,masks=[0xFF0000,0xFF00,0xFF,0xFF000000]),b'',pix32)
write('b_32_8888_v5.bmp',info(W,H,32,3,size=124,masks=[0xFF0000,0xFF00,0xFF,0xFF000000]),b'',pix32)
write('b_32_1010102_v5.bmp',info(W,H,32,3,size=124,masks=[0x3FF00000,0xFFC00,0x3FF,0xC0000000]),b'',pix32)
write('b_32_odd_v3.bmp',info(W,H,32,3,size=56,masks=[0x7F,0x3F80,0x1C000,0x0]),b'',pix32)
write('b_32_bad_mask.bmp',info(W,H,32,3,size=56,masks=[0x5,0x3F80,0x1C000,0x0]),b'',pix32)
# RLE8
def rle8():
    out=bytearray()
    for y in range(H):
        x=0
        if y==3:
            out+=bytes([0,0]); continue   # immediate EOL
        if y==5:
            out+=bytes([0,2,4,1]); x+=4   # delta dx4 dy1 -> row6
        while x<W:
            r=rng.integers(0,3)
            if r==0:
                n=int(min(W-x,rng.integers(1,6))); out+=bytes([n,int(rng.integers(0,256))]); x+=n
            elif r==1 and W-x>=3:
                n=int(min(W-x,rng.integers(3,8))); out+=bytes([0,n])+bytes(int(v) for v in rng.integers(0,256,n))+(b'\0' if n%2 else b''); x+=n
            else:
                out+=bytes([1,int(rng.integers(0,256))]); x+=1
        out+=bytes([0,0])
        if y==9: out+=bytes([0,1]); break
    return bytes(out)
pal256=b''.join(bytes([int(v) for v in rng.integers(0,256,3)])+b'\0' for _ in range(256))
write('b_rle8.bmp',info(W,H,8,1),pal256,rle8())
# RLE8 with overlong run (clamped)
write('b_rle8_long.bmp',info(W,H,8,1),pal256,bytes([200,7,0,0])*H+bytes([0,1]))
def rle4():
    out=bytearray()
    for y in range(H):
        x=0
        while x<W:
            r=rng.integers(0,2)
            if r==0:
                n=int(min(W-x,rng.integers(1,6))); out+=bytes([n,int(rng.integers(0,256))]); x+=n
            elif W-x>=3:
                n=int(min(W-x,rng.integers(3,9))); nb=(n+1)//2; nb+=nb&1
                out+=bytes([0,n])+bytes(int(v) for v in rng.integers(0,256,nb)); x+=n
            else:
                out+=bytes([1,int(rng.integers(0,256))]); x+=1
        out+=bytes([0,0])
    out+=bytes([0,1])
    return bytes(out)
pal16=b''.join(bytes([int(v) for v in rng.integers(0,256,3)])+b'\0' for _ in range(16))
write('b_rle4.bmp',info(W,H,4,2),pal16,rle4())
# RLE4 run too long -> error
write('b_rle4_long.bmp',info(W,H,4,2),pal16,bytes([200,7,0,0])*H+bytes([0,1]))
# RLE8 truncated stream
write('b_rle8_trunc.bmp',info(W,H,8,1),pal256,rle8()[:20])
# truncated pixel data
write('b_24_trunc.bmp',info(W,H,24,0),b'',pix24[:100])
# Width > 65535 narrow
write('b_wide.bmp',info(70000,8,1,0),b'\0\0\0\0\xff\xff\xff\0',b'')
# bad planes
hdr=bytearray(info(W,H,24,0)); hdr[12:14]=b'\x02\x00'
write('b_planes.bmp',bytes(hdr),b'',pix24)
write('b_comp4.bmp',info(W,H,24,4),b'',pix24)
write('b_comp99.bmp',info(W,H,24,99),b'',pix24)
write('b_hdr30.bmp',struct.pack('<I',30)+b'\0'*26,b'',pix24)
write('b_hdr8.bmp',struct.pack('<I',8)+b'\0'*4,b'',pix24)
write('b_rle_topdown.bmp',info(W,-H,8,1),pal256,rle8())
write('b_pal_toomany.bmp',info(W,H,4,0,colors=17),pal16,rows_pad([packbits(r,4) for r in rng.integers(0,16,(H,W))]))
write('b_negwidth.bmp',info(-W,H,24,0),b'',pix24)
