// three.js' own IES reader, run under plain node over many files in one process.
//
//   node read_ies.mjs --out DIR [FILE...]
//
// With no FILE, the paths come on stdin: a JSON list, or one path a line (each file read as its
// line arrives, so a caller can stream paths while it is still writing the files).
//
// For each input, in order, IESLoader.parse (three 0.187, loader.type = FloatType; parse needs
// no DOM: it builds a DataTexture from the text) gives a texture whose data are written raw to
// DIR/<index>.f32 (little-endian Float32, width x height values, index v + h x width: v the
// vertical sample at v x 180 / (width - 1) degrees, h the horizontal one at h degrees), and one
// JSON line goes to stdout:
//
//   {"index", "path", "ok": true, "width", "height", "type", "values", "data", "min", "max",
//    "nonfinite", "ms"}   or   {"index", "path", "ok": false, "error", "ms"}
//
// A file that throws in the loader is reported as such and the next one is read.
//
//   node read_ies.mjs --frame                  (JSON on stdin)
//
// reads {"lights": [{"position", "target", "up", "angle", "points": [[x, y, z], ...]}]}; for
// each light it builds the IESSpotLight of three/webgpu with that position, target, shadow
// camera up and cone angle, updates its shadow matrices as the renderer does, and for each
// point computes the IES texture coordinates with the arithmetic of
// IESSpotLightNode.getSpotAttenuation (transcribed from its node graph: the projected light
// coordinate's twist angle and the angle off the spot axis), printed as one JSON line per
// light: {"gamma": [...], "c": [...]} in file degrees (gamma from the spot's axis, C the file's
// horizontal angle that row of the texture holds).

import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { createInterface } from 'node:readline';
import { FloatType } from 'three';
import { IESLoader } from 'three/examples/jsm/loaders/IESLoader.js';

function fileReader( out ) {

	mkdirSync( out, { recursive: true } );
	const loader = new IESLoader();
	loader.type = FloatType;
	let index = 0;
	return ( path ) => {

		const t0 = performance.now();
		const record = { index, path };
		try {

			const texture = loader.parse( readFileSync( path, 'latin1' ) );
			const { data, width, height } = texture.image;
			if ( ! ( data instanceof Float32Array ) ) throw new Error( `texture data is ${ data && data.constructor.name }, not Float32Array` );
			let min = Infinity, max = - Infinity, nonfinite = 0;
			for ( const x of data ) {

				if ( ! Number.isFinite( x ) ) {

					nonfinite ++;
					continue;

				}

				if ( x < min ) min = x;
				if ( x > max ) max = x;

			}

			const file = join( out, `${ index }.f32` );
			writeFileSync( file, Buffer.from( data.buffer, data.byteOffset, data.byteLength ) );
			Object.assign( record, { ok: true, width, height,
				type: texture.type === FloatType ? 'float' : String( texture.type ),
				values: data.length, data: file, min, max, nonfinite } );

		} catch ( err ) {

			Object.assign( record, { ok: false, error: `${ err && err.name }: ${ err && err.message }` } );

		}

		record.ms = performance.now() - t0;
		index ++;
		process.stdout.write( JSON.stringify( record ) + '\n' );

	};

}

async function readPaths( read ) {

	// one path a line, each read as it comes; or a JSON list (the first line opens with "[")
	const lines = createInterface( { input: process.stdin, crlfDelay: Infinity } );
	let json = null;
	for await ( const line of lines ) {

		if ( json !== null ) {

			json.push( line );

		} else if ( line.trimStart().startsWith( '[' ) ) {

			json = [ line ];

		} else if ( line.trim() !== '' ) {

			read( line );

		}

	}

	if ( json !== null ) JSON.parse( json.join( '\n' ) ).forEach( read );

}

async function frame() {

	const { IESSpotLight, Vector3, Vector4 } = await import( 'three/webgpu' );
	const { lights } = JSON.parse( readFileSync( 0, 'utf8' ) );
	const texWidth = 180, texHeight = 360;   // what IESLoader makes of a file of 0-360 planes
	for ( const spec of lights ) {

		const light = new IESSpotLight( 0xffffff, 1 );
		if ( spec.angle !== undefined ) light.angle = spec.angle;
		light.position.fromArray( spec.position );
		light.target.position.fromArray( spec.target );
		if ( spec.up ) light.shadow.camera.up.fromArray( spec.up );
		light.updateMatrixWorld( true );
		light.target.updateMatrixWorld( true );
		light.shadow.updateMatrices( light );   // what lightShadowMatrix() does without shadows
		const pos = new Vector3().setFromMatrixPosition( light.matrixWorld );
		const tgt = new Vector3().setFromMatrixPosition( light.target.matrixWorld );
		const toLight = pos.clone().sub( tgt ).normalize();        // lightTargetDirection
		const gamma = [], c = [];
		for ( const p of spec.points ) {

			const world = new Vector3().fromArray( p );
			// angleCos = lightDirection . lightTargetDirection (surface -> light, target -> light)
			const angleCos = pos.clone().sub( world ).normalize().dot( toLight );
			// lightProjectionUV: shadow.matrix x position, divided by w; then .sub( 0.5 )
			const h = new Vector4( world.x, world.y, world.z, 1 ).applyMatrix4( light.shadow.matrix );
			const lx = h.x / h.w - 0.5, ly = h.y / h.w - 0.5;
			// twistAngle = remap( atan( y, x ), -PI, PI ) + 0.5 / height;
			// tiltAngle = remap( acos( angleCos ), 0, PI, 0.5 / width, 1 - 0.5 / width )
			const twist = ( Math.atan2( ly, lx ) + Math.PI ) / ( 2 * Math.PI ) + 0.5 / texHeight;
			const inset = 0.5 / texWidth;
			const tilt = inset + Math.acos( Math.max( - 1, Math.min( 1, angleCos ) ) ) / Math.PI * ( 1 - 2 * inset );
			// texel coordinates (linear filtering: texel k's centre at (k + 0.5) / size), then the
			// file angles those texels hold (IESLoader: v at v x 180 / 179 degrees, h at h degrees)
			const v = tilt * texWidth - 0.5, row = twist * texHeight - 0.5;
			gamma.push( v * 180 / ( texWidth - 1 ) );
			c.push( ( ( row % texHeight ) + texHeight ) % texHeight );

		}

		process.stdout.write( JSON.stringify( { gamma, c } ) + '\n' );

	}

}

const args = process.argv.slice( 2 );
if ( args[ 0 ] === '--frame' ) {

	await frame();

} else {

	const at = args.indexOf( '--out' );
	if ( at < 0 || at + 1 >= args.length ) {

		process.stderr.write( 'usage: node read_ies.mjs --out DIR [FILE...] (or a JSON list of paths on stdin)\n' );
		process.exit( 2 );

	}

	const out = args[ at + 1 ];
	const files = args.filter( ( _, i ) => i !== at && i !== at + 1 );
	const read = fileReader( out );
	if ( files.length ) files.forEach( read );
	else await readPaths( read );

}
